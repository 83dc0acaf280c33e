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
  actuator_lag: 0.0
  sensor_noise: 0.0
  sensor_height_error: 0.0
  randomize: []
  plant_kwargs: []
  spinup_time: null
  spinup_seed: 0
  actuation: lower
  alpha_y: 1.0
  ny: 16
algo: ars
policy: LinearPolicy
hyperparams:
  policy: LinearPolicy
  n_delta: 8
  n_top: 4
  delta_std: 0.05
  learning_rate: 0.1
  zero_policy: true
vecnormalize:
  gamma: 0.99
  norm_obs: true
  norm_reward: false
multiagent:
  window: 1
  history: 1
  local_weight: 0.0
common_starts: true
seed: 1
train_env_seeds_from: 1001000
num_envs: 1
workers: 1
timesteps: 40000000
env_steps: 156250
config_file: /work/runs/rbc3d/ars_lr01_4e7.yaml
wall_s: 4239.24
evaluation:
  episodes: 8
  seeds_from: 10001
  env_kwargs: {}
  mean_return: -44.96301756205503
  std_return: 0.3806131967420918
  zero_control_mean_return: -417.82532523572445
package_version: 0.2.0
provenance:
  flowenvs_version: 0.2.0
  git_commit: ac8af0f6c754293e6db07679877833d39b19905b
  python: 3.11.7
  platform: Linux-6.18.44-fc-v5701-x86_64-with-glibc2.36
  numpy: 2.4.6
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
command: baselines/train.py RBCSuppress3D-v0 --algo ars --seed 1 --config /work/runs/rbc3d/ars_lr01_4e7.yaml
  --out /work/runs/rbc3d/ars01-4e7-seed1 --quiet
