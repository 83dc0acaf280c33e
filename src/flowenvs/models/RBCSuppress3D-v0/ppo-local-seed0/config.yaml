env_id: RBCSuppress3D-v0
env_kwargs: {}
env_config:
  Ra: 10000.0
  Pr: 7.0
  alpha_x: 1.0
  nx: 16
  nz: 25
  dt: 0.0004
  scheme: sbdf2
  sensor_heights:
  - 0.2
  - 0.5
  - 0.8
  control_interval: 5
  episode_time: 0.6
  theta_max: 1.5
  n_act: 16
  n_obs: 16
  control_penalty: 0.01
  noise: 1.0e-06
  zero_mean_action: true
  max_theta_rms: 10.0
  linear: false
  reward: nusselt
  initial_state: rolls
  init_amplitude: 0.01
  ra_schedule: []
  random_phase: true
  alpha_y: 1.0
  ny: 16
algo: ppo
policy: MlpPolicy
hyperparams:
  policy: MlpPolicy
  n_steps: 25
  batch_size: 3200
  n_epochs: 5
  learning_rate: 0.001
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    log_std_init: -1.0
    net_arch:
      pi: []
      vf:
      - 64
      - 64
vecnormalize:
  gamma: 0.98
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
multiagent:
  window: 1
  history: 1
  local_weight: 0.0
seed: 0
train_env_seeds_from: 1000000
num_envs: 4
workers: 1
timesteps: 12000000
env_steps: 46875
config_file: /work/main/baselines/configs/RBCSuppress3D-v0.yaml
wall_s: 997.43
evaluation:
  episodes: 2
  seeds_from: 10000
  mean_return: -204.5385048314929
  std_return: 1.2671069875359535
  zero_control_mean_return: -417.82532703876495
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
command: baselines/train.py RBCSuppress3D-v0 --seed 0 --out results/RBCSuppress3D-v0/ppo-local-seed0
  --eval-episodes 2
