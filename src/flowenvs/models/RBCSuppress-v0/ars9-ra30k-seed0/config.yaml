env_id: RBCSuppress-v0
env_kwargs:
  Ra: 30000.0
  nx: 64
  nz: 33
  dt: 0.0004
  control_interval: 5
  episode_time: 0.6
  initial_state: modes
  init_amplitude: 0.0001
  reward: log_quadratic
  control_penalty: 0.0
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
  Ra: 30000.0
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
  control_penalty: 0.0
  noise: 1.0e-06
  zero_mean_action: true
  max_theta_rms: 10.0
  linear: false
  reward: log_quadratic
  initial_state: modes
  init_amplitude: 0.0001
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
algo: ars
policy: LinearPolicy
hyperparams:
  policy: LinearPolicy
  policy_kwargs:
    with_bias: true
  n_delta: 8
  n_top: 4
  delta_std: 0.05
  learning_rate: 0.1
  zero_policy: false
vecnormalize:
  gamma: 0.99
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
  training: false
multiagent:
  window: 1
  history: 1
  local_weight: 0.0
common_starts: true
init_from:
  path: RBCSuppress-v0/ars9-ra25k-seed2
  env_kwargs:
    Ra: 25000.0
    nx: 64
    nz: 33
    dt: 0.0004
    control_interval: 5
    episode_time: 0.6
    initial_state: modes
    init_amplitude: 0.0001
    reward: log_quadratic
    control_penalty: 0.0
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
  timesteps: 5000000
  env_steps: 156250
  wall_s: 558.87
  seed: 2
  evaluation:
    episodes: 8
    seeds_from: 10002
    env_kwargs:
      Ra: 25000.0
      nx: 64
      nz: 33
      dt: 0.0004
      control_interval: 5
      episode_time: 0.6
      initial_state: modes
      init_amplitude: 0.0001
      reward: log_quadratic
      control_penalty: 0.0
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
    mean_return: 1529.100874820011
    std_return: 50.109094287155386
    zero_control_mean_return: -3259.567606420256
  std: null
  init_from:
    path: RBCSuppress-v0/ars9-ra22k-seed2
    env_kwargs:
      Ra: 22500.0
      nx: 64
      nz: 33
      dt: 0.0004
      control_interval: 5
      episode_time: 0.6
      initial_state: modes
      init_amplitude: 0.0001
      reward: log_quadratic
      control_penalty: 0.0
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
    timesteps: 5000000
    env_steps: 156250
    wall_s: 574.41
    seed: 2
    evaluation:
      episodes: 8
      seeds_from: 10002
      env_kwargs:
        Ra: 22500.0
        nx: 64
        nz: 33
        dt: 0.0004
        control_interval: 5
        episode_time: 0.6
        initial_state: modes
        init_amplitude: 0.0001
        reward: log_quadratic
        control_penalty: 0.0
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
      mean_return: 952.4373879514314
      std_return: 120.44588127938067
      zero_control_mean_return: -2842.071387385018
    std: null
    init_from:
      path: RBCSuppress-v0/ppo9-ra20k-seed2
      env_kwargs:
        Ra: 20000.0
        initial_state: modes
        init_amplitude: 0.0001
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
        nx: 64
        nz: 33
        dt: 0.0004
        control_interval: 5
        episode_time: 0.6
        reward: log_quadratic
        control_penalty: 0
      timesteps: 10000000
      env_steps: 312500
      wall_s: 831.71
      seed: 2
      evaluation:
        episodes: 8
        seeds_from: 10002
        env_kwargs:
          Ra: 20000.0
          initial_state: modes
          init_amplitude: 0.0001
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
          nx: 64
          nz: 33
          dt: 0.0004
          control_interval: 5
          episode_time: 0.6
          reward: log_quadratic
          control_penalty: 0
        mean_return: 122.22352304002561
        std_return: 29.794418508193917
        zero_control_mean_return: -2171.089619817212
      std: null
      init_from:
        path: RBCSuppress-v0/ppo9-ra15k-seed2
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
        timesteps: 10000000
        env_steps: 312500
        wall_s: 613.62
        seed: 2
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
        std: 0.06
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
seed: 0
train_env_seeds_from: 1000000
num_envs: 1
workers: 1
timesteps: 5000000
env_steps: 156250
config_file: /work/runs/s40/ars9-ra30k.yaml
wall_s: 459.31
evaluation:
  episodes: 8
  seeds_from: 10000
  env_kwargs:
    Ra: 30000.0
    nx: 64
    nz: 33
    dt: 0.0004
    control_interval: 5
    episode_time: 0.6
    initial_state: modes
    init_amplitude: 0.0001
    reward: log_quadratic
    control_penalty: 0.0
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
  mean_return: 1634.8664435693063
  std_return: 37.652520957919556
  zero_control_mean_return: -3285.6451082611457
package_version: 0.2.0
provenance:
  flowenvs_version: 0.2.0
  git_commit: 0f2bb851a7a0bb205d3a0bc2727a859cb94c096c
  python: 3.11.7
  platform: Linux-6.18.44-fc-v5725-x86_64-with-glibc2.36
  numpy: 2.4.6
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  kernels: numba 0.68.1
command: baselines/train.py RBCSuppress-v0 --algo ars --seed 0 --config /work/runs/s40/ars9-ra30k.yaml
  --out /work/runs/s40/ars9-ra30kQ-seed0
