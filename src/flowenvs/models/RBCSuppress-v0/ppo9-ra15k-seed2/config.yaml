env_id: RBCSuppress-v0
env_kwargs:
  Ra: 15000.0
  initial_state: modes
  init_amplitude: 0.01
  sensor_heights:
  - 0.1
  - 0.2
  - 0.3
  - 0.4
  - 0.5
  - 0.6
  - 0.7
  - 0.8
  - 0.9
env_config:
  Ra: 15000.0
  Pr: 7.0
  alpha_x: 1.0
  nx: 64
  nz: 33
  dt: 0.0004
  scheme: sbdf2
  sensor_heights:
  - 0.1
  - 0.2
  - 0.3
  - 0.4
  - 0.5
  - 0.6
  - 0.7
  - 0.8
  - 0.9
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
  observation_dtype: float32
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
  path: RBCSuppress-v0/ppo9-local-seed2
  env_kwargs:
    sensor_heights:
    - 0.1
    - 0.2
    - 0.3
    - 0.4
    - 0.5
    - 0.6
    - 0.7
    - 0.8
    - 0.9
  timesteps: 10000000
  env_steps: 312500
  wall_s: 581.79
  seed: 2
  evaluation:
    episodes: 8
    seeds_from: 10002
    env_kwargs:
      sensor_heights:
      - 0.1
      - 0.2
      - 0.3
      - 0.4
      - 0.5
      - 0.6
      - 0.7
      - 0.8
      - 0.9
    mean_return: -58.6603084211184
    std_return: 1.1732489399938653
    zero_control_mean_return: -479.42190328240395
  std: 0.06
  init_from: null
seed: 2
train_env_seeds_from: 1002000
num_envs: 8
workers: 1
timesteps: 10000000
env_steps: 312500
config_file: baselines/configs/curriculum/RBCSuppress-v0-ra15k.yaml
wall_s: 613.62
evaluation:
  episodes: 8
  seeds_from: 10002
  env_kwargs:
    Ra: 15000.0
    initial_state: modes
    init_amplitude: 0.01
    sensor_heights:
    - 0.1
    - 0.2
    - 0.3
    - 0.4
    - 0.5
    - 0.6
    - 0.7
    - 0.8
    - 0.9
  mean_return: -47.11358565866756
  std_return: 123.46627261148649
  zero_control_mean_return: -532.6942963116053
package_version: 0.2.0
provenance:
  flowenvs_version: 0.2.0
  git_commit: aaffa8bfed11f3736e41f0c4201ebadaa51684cf
  python: 3.11.7
  platform: Linux-6.18.44-fc-v5725-x86_64-with-glibc2.36
  numpy: 2.4.6
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  kernels: numba 0.68.1
command: baselines/train.py RBCSuppress-v0 --algo ppo --seed 2 --config baselines/configs/curriculum/RBCSuppress-v0-ra15k.yaml
  --kw sensor_heights=0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9 --kw init_amplitude=1e-2
  --init /work/runs/s39/ppo9-seed{seed} --init-std 0.06 --out /work/runs/s39/ppo9-ra15kC-seed2
