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
  path: /work/runs/cur/ra15k-seed0
  env_kwargs:
    Ra: 15000.0
    initial_state: modes
    init_amplitude: 0.0001
  timesteps: 10000000
  env_steps: 312500
  wall_s: 1029.1
  seed: 0
  evaluation:
    episodes: 8
    seeds_from: 10000
    env_kwargs:
      Ra: 15000.0
      initial_state: modes
      init_amplitude: 0.0001
    mean_return: -0.0006788752817437071
    std_return: 0.00039579968823473885
    zero_control_mean_return: -500.0517876146871
  std: 0.06
  init_from:
    path: RBCSuppress-v0/ppo-local-seed0
    env_kwargs: {}
    timesteps: 10000000
    env_steps: 312500
    wall_s: 711.18
    seed: 0
    evaluation:
      episodes: 4
      seeds_from: 10000
      mean_return: -59.75150810685089
      std_return: 1.9542595224377335
      zero_control_mean_return: -479.42190301418304
    std: null
    init_from: null
seed: 0
train_env_seeds_from: 1000000
num_envs: 8
workers: 1
timesteps: 10000000
env_steps: 312500
config_file: baselines/configs/curriculum/RBCSuppress-v0-ra15k.yaml
wall_s: 1064.14
evaluation:
  episodes: 8
  seeds_from: 10000
  env_kwargs:
    Ra: 15000.0
    initial_state: modes
    init_amplitude: 0.01
  mean_return: -42.4447714163407
  std_return: 109.87820824072104
  zero_control_mean_return: -534.1711085420247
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
command: baselines/train.py RBCSuppress-v0 --algo ppo --seed 0 --config baselines/configs/curriculum/RBCSuppress-v0-ra15k.yaml
  --kw init_amplitude=1e-2 --init /work/runs/cur/ra15k-seed{seed} --init-std 0.06
  --out /work/runs/cur/ra15kB-seed0 --quiet
