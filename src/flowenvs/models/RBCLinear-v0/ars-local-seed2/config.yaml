env_id: RBCLinear-v0
env_kwargs: {}
env_config:
  Ra: 10000.0
  Pr: 7.0
  alpha_x: 3.0
  nx: 4
  nz: 17
  dt: 0.0004
  scheme: sbdf2
  sensor_heights:
  - 0.2
  - 0.5
  - 0.8
  control_interval: 5
  episode_time: 0.05
  theta_max: 1.5
  n_act: 4
  n_obs: 4
  control_penalty: 0.01
  noise: 0.0
  zero_mean_action: true
  max_theta_rms: 1.0
  linear: true
  reward: quadratic
  initial_state: modes
  init_amplitude: 0.01
  ra_schedule: []
  random_phase: true
algo: ars
policy: LinearPolicy
hyperparams:
  policy: LinearPolicy
  n_delta: 8
  n_top: 4
  delta_std: 0.05
  learning_rate: 0.03
  zero_policy: true
vecnormalize:
  gamma: 0.99
  norm_obs: true
  norm_reward: false
multiagent:
  window: 1
  history: 1
  local_weight: 0.0
seed: 2
train_env_seeds_from: 1002000
num_envs: 8
workers: 1
timesteps: 8000000
env_steps: 2000000
config_file: /work/main/baselines/configs/RBCLinear-v0.yaml
wall_s: 394.5
evaluation:
  episodes: 8
  seeds_from: 10002
  mean_return: -1041.1484442949295
  std_return: 1.4124665990625086e-05
  zero_control_mean_return: -4256.179219841957
package_version: 0.2.0
provenance:
  flowenvs_version: 0.2.0
  git_commit: 7d62a7164bd9901a9895c550aae3602a2970e7ac
  python: 3.11.7
  platform: Linux-6.18.44-fc-v2633-x86_64-with-glibc2.36
  numpy: 2.4.6
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
command: baselines/train.py RBCLinear-v0 --algo ars --seed 2 --out results/RBCLinear-v0/ars-local-seed2
  --eval-episodes 8 --quiet
