env_id: RBCSuppress-v0
env_kwargs:
  Ra: 15000.0
  initial_state: modes
  init_amplitude: 0.01
env_config:
  Ra: 15000.0
  Pr: 7.0
  alpha_x: 1.0
  nx: 64
  nz: 33
  dt: 0.0004
  scheme: sbdf2
  sensor_heights:
  - 0.2
  - 0.5
  - 0.8
  control_interval: 5
  episode_time: 0.6
  theta_max: 1.5
  n_act: 32
  n_obs: 32
  control_penalty: 0.01
  noise: 1.0e-06
  zero_mean_action: true
  max_theta_rms: 10.0
  linear: false
  reward: nusselt
  initial_state: modes
  init_amplitude: 0.01
  ra_schedule: []
  random_phase: true
  actuator_lag: 0.0
  sensor_noise: 0.0
  sensor_height_error: 0.0
  randomize: []
  plant_kwargs: []
  spinup_time: null
  spinup_seed: 0
  actuation: lower
algo: ppo
policy: MlpPolicy
hyperparams:
  policy: MlpPolicy
  n_steps: 100
  batch_size: 3200
  n_epochs: 5
  learning_rate: 0.001
  gamma: 0.99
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
  gamma: 0.99
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
  training: false
multiagent:
  window: 1
  history: 1
  local_weight: 0.0
common_starts: false
init_from:
  path: /work/runs/cur/ra15k-seed1
  env_kwargs:
    Ra: 15000.0
    initial_state: modes
    init_amplitude: 0.0001
  timesteps: 10000000
  env_steps: 312500
  wall_s: 1037.73
  seed: 1
  evaluation:
    episodes: 8
    seeds_from: 10001
    env_kwargs:
      Ra: 15000.0
      initial_state: modes
      init_amplitude: 0.0001
    mean_return: -69.75037970852875
    std_return: 4.985544391542856
    zero_control_mean_return: -501.35763913353037
  std: 0.06
  init_from:
    path: RBCSuppress-v0/ppo-local-seed1
    env_kwargs: {}
    timesteps: 10000000
    env_steps: 312500
    wall_s: 731.8
    seed: 1
    evaluation:
      episodes: 4
      seeds_from: 10001
      mean_return: -44.0724609043682
      std_return: 0.042799525794112635
      zero_control_mean_return: -479.4219017922878
    std: null
    init_from: null
seed: 1
train_env_seeds_from: 1001000
num_envs: 8
workers: 1
timesteps: 10000000
env_steps: 312500
config_file: baselines/configs/curriculum/RBCSuppress-v0-ra15k.yaml
wall_s: 1102.72
evaluation:
  episodes: 8
  seeds_from: 10001
  env_kwargs:
    Ra: 15000.0
    initial_state: modes
    init_amplitude: 0.01
  mean_return: -240.17440109010204
  std_return: 20.890157765459673
  zero_control_mean_return: -534.648555563992
package_version: 0.2.0
provenance:
  flowenvs_version: 0.2.0
  git_commit: 76f318dca79a65204cc2ea31968a9b32a1546a95
  python: 3.11.7
  platform: Linux-6.18.44-fc-v5701-x86_64-with-glibc2.36
  numpy: 2.4.6
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
command: baselines/train.py RBCSuppress-v0 --algo ppo --seed 1 --config baselines/configs/curriculum/RBCSuppress-v0-ra15k.yaml
  --kw init_amplitude=1e-2 --init /work/runs/cur/ra15k-seed{seed} --init-std 0.06
  --out /work/runs/cur/ra15kB-seed1 --quiet
