env_id: RBCSuppress-v0
env_kwargs:
  Ra: 77500
  nx: 64
  nz: 33
  dt: 0.0004
  control_interval: 5
  episode_time: 2.4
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
  n_act: 48
  n_obs: 48
env_config:
  Ra: 77500.0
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
  episode_time: 2.4
  theta_max: 1.5
  n_act: 48
  n_obs: 48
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
  delta_std: 0.005
  learning_rate:
    linear:
    - 0.01
    - 0.001
  zero_policy: false
vecnormalize:
  gamma: 0.99
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
  training: false
multiagent:
  window: 5
  history: 1
  local_weight: 0.0
  symmetric: true
common_starts: true
init_from:
  path: RBCSuppress-v0/ars48w5s-ra775kl-seed1
  env_kwargs:
    Ra: 77500
    nx: 64
    nz: 33
    dt: 0.0004
    control_interval: 5
    episode_time: 2.4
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
    n_act: 48
    n_obs: 48
  timesteps: 10000000
  env_steps: 208333
  wall_s: 1370.09
  seed: 1
  evaluation:
    episodes: 8
    seeds_from: 10001
    env_kwargs:
      Ra: 77500
      nx: 64
      nz: 33
      dt: 0.0004
      control_interval: 5
      episode_time: 2.4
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
      n_act: 48
      n_obs: 48
    mean_return: -3354.2762562073767
    std_return: 608.286977028562
    zero_control_mean_return: -13736.245487213135
  std: null
  init_from:
    path: /work/runs/s47/ars48w5s-ra775kl2-seed0
    env_kwargs:
      Ra: 77500
      nx: 64
      nz: 33
      dt: 0.0004
      control_interval: 5
      episode_time: 2.4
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
      n_act: 48
      n_obs: 48
    timesteps: 10000000
    env_steps: 208333
    wall_s: 1219.66
    seed: 0
    evaluation:
      episodes: 8
      seeds_from: 10000
      env_kwargs:
        Ra: 77500
        nx: 64
        nz: 33
        dt: 0.0004
        control_interval: 5
        episode_time: 2.4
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
        n_act: 48
        n_obs: 48
      mean_return: -3355.2530322894454
      std_return: 732.8814581898192
      zero_control_mean_return: -13736.302782777697
    std: null
    init_from:
      path: /work/runs/s47/ars48w5s-ra775kl-seed1
      env_kwargs:
        Ra: 77500
        nx: 64
        nz: 33
        dt: 0.0004
        control_interval: 5
        episode_time: 2.4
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
        n_act: 48
        n_obs: 48
      timesteps: 10000000
      env_steps: 208333
      wall_s: 800.06
      seed: 1
      evaluation:
        episodes: 8
        seeds_from: 10001
        env_kwargs:
          Ra: 77500
          nx: 64
          nz: 33
          dt: 0.0004
          control_interval: 5
          episode_time: 2.4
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
          n_act: 48
          n_obs: 48
        mean_return: -2979.389081424102
        std_return: 577.8934714162943
        zero_control_mean_return: -13736.245487213135
      std: null
      init_from:
        path: RBCSuppress-v0/ars48w5s-ra7625k-seed2
        env_kwargs:
          Ra: 76250
          nx: 64
          nz: 33
          dt: 0.0004
          control_interval: 5
          episode_time: 1.2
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
          n_act: 48
          n_obs: 48
        timesteps: 10000000
        env_steps: 208333
        wall_s: 1060.95
        seed: 2
        evaluation:
          episodes: 8
          seeds_from: 10002
          env_kwargs:
            Ra: 76250
            nx: 64
            nz: 33
            dt: 0.0004
            control_interval: 5
            episode_time: 1.2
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
            n_act: 48
            n_obs: 48
          mean_return: -811.7489784922218
          std_return: 328.1286952982034
          zero_control_mean_return: -6828.5348145682365
        std: null
        init_from:
          path: RBCSuppress-v0/ars48w5s-ra75kb-seed2
          env_kwargs:
            Ra: 75000
            nx: 64
            nz: 33
            dt: 0.0004
            control_interval: 5
            episode_time: 1.2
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
            n_act: 48
            n_obs: 48
          timesteps: 10000000
          env_steps: 208333
          wall_s: 402.32
          seed: 2
          evaluation:
            episodes: 8
            seeds_from: 10002
            env_kwargs:
              Ra: 75000
              nx: 64
              nz: 33
              dt: 0.0004
              control_interval: 5
              episode_time: 1.2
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
              n_act: 48
              n_obs: 48
            mean_return: -612.4702149989898
            std_return: 269.04099500358245
            zero_control_mean_return: -6826.572075534612
          std: null
          init_from:
            path: RBCSuppress-v0/ars48w5s-ra75k-seed0
            env_kwargs:
              Ra: 75000
              nx: 64
              nz: 33
              dt: 0.0004
              control_interval: 5
              episode_time: 1.2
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
              n_act: 48
              n_obs: 48
            timesteps: 10000000
            env_steps: 208333
            wall_s: 563.96
            seed: 0
            evaluation:
              episodes: 8
              seeds_from: 10000
              env_kwargs:
                Ra: 75000
                nx: 64
                nz: 33
                dt: 0.0004
                control_interval: 5
                episode_time: 1.2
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
                n_act: 48
                n_obs: 48
              mean_return: -1077.0040428460343
              std_return: 222.45013890975693
              zero_control_mean_return: -6827.571945725009
            std: null
            init_from:
              path: RBCSuppress-v0/ars48w5s-ra725k-seed2
              env_kwargs:
                Ra: 72500
                nx: 64
                nz: 33
                dt: 0.0004
                control_interval: 5
                episode_time: 1.2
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
                n_act: 48
                n_obs: 48
              timesteps: 10000000
              env_steps: 208333
              wall_s: 506.29
              seed: 2
              evaluation:
                episodes: 8
                seeds_from: 10002
                env_kwargs:
                  Ra: 72500
                  nx: 64
                  nz: 33
                  dt: 0.0004
                  control_interval: 5
                  episode_time: 1.2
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
                  n_act: 48
                  n_obs: 48
                mean_return: -602.8270850102999
                std_return: 422.9649815996058
                zero_control_mean_return: -6825.3302835561335
              std: null
              init_from:
                path: RBCSuppress-v0/ars48w5s-ra6875k-seed0
                env_kwargs:
                  Ra: 68750
                  nx: 64
                  nz: 33
                  dt: 0.0004
                  control_interval: 5
                  episode_time: 1.2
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
                  n_act: 48
                  n_obs: 48
                timesteps: 10000000
                env_steps: 208333
                wall_s: 574.46
                seed: 0
                evaluation:
                  episodes: 8
                  seeds_from: 10000
                  env_kwargs:
                    Ra: 68750
                    nx: 64
                    nz: 33
                    dt: 0.0004
                    control_interval: 5
                    episode_time: 1.2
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
                    n_act: 48
                    n_obs: 48
                  mean_return: 266.4504838378489
                  std_return: 189.59637454385023
                  zero_control_mean_return: -6821.515395140275
                std: null
                init_from:
                  path: RBCSuppress-v0/ars48w5s-ra65k-seed1
                  env_kwargs:
                    Ra: 65000
                    nx: 64
                    nz: 33
                    dt: 0.0004
                    control_interval: 5
                    episode_time: 1.2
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
                    n_act: 48
                    n_obs: 48
                  timesteps: 10000000
                  env_steps: 208333
                  wall_s: 548.42
                  seed: 1
                  evaluation:
                    episodes: 8
                    seeds_from: 10001
                    env_kwargs:
                      Ra: 65000
                      nx: 64
                      nz: 33
                      dt: 0.0004
                      control_interval: 5
                      episode_time: 1.2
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
                      n_act: 48
                      n_obs: 48
                    mean_return: 432.40132817694393
                    std_return: 263.389520406127
                    zero_control_mean_return: -6817.117464246228
                  std: null
                  init_from:
                    path: RBCSuppress-v0/ars48w5s-ra60k-seed1
                    env_kwargs:
                      Ra: 60000
                      nx: 64
                      nz: 33
                      dt: 0.0004
                      control_interval: 5
                      episode_time: 1.2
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
                      n_act: 48
                      n_obs: 48
                    timesteps: 10000000
                    env_steps: 208333
                    wall_s: 973.99
                    seed: 1
                    evaluation:
                      episodes: 8
                      seeds_from: 10001
                      env_kwargs:
                        Ra: 60000
                        nx: 64
                        nz: 33
                        dt: 0.0004
                        control_interval: 5
                        episode_time: 1.2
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
                        n_act: 48
                        n_obs: 48
                      mean_return: 1474.0504187858896
                      std_return: 123.40111119296907
                      zero_control_mean_return: -6811.933766392991
                    std: null
                    init_from:
                      path: RBCSuppress-v0/ars9-ra525k-seed0
                      env_kwargs:
                        Ra: 52500.0
                        nx: 64
                        nz: 33
                        dt: 0.0004
                        control_interval: 5
                        episode_time: 1.2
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
                      timesteps: 10000000
                      env_steps: 312500
                      wall_s: 921.95
                      seed: 0
                      evaluation:
                        episodes: 8
                        seeds_from: 10000
                        env_kwargs:
                          Ra: 52500.0
                          nx: 64
                          nz: 33
                          dt: 0.0004
                          control_interval: 5
                          episode_time: 1.2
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
                        mean_return: 64.2902414786513
                        std_return: 314.8192791966457
                        zero_control_mean_return: -6798.691077801399
                      std: null
                      init_from:
                        path: RBCSuppress-v0/ars9-ra475k-seed2
                        env_kwargs:
                          Ra: 47500.0
                          nx: 64
                          nz: 33
                          dt: 0.0004
                          control_interval: 5
                          episode_time: 1.2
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
                        timesteps: 10000000
                        env_steps: 312500
                        wall_s: 958.87
                        seed: 2
                        evaluation:
                          episodes: 8
                          seeds_from: 10002
                          env_kwargs:
                            Ra: 47500.0
                            nx: 64
                            nz: 33
                            dt: 0.0004
                            control_interval: 5
                            episode_time: 1.2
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
                          mean_return: 2896.5593254967534
                          std_return: 295.95755481782044
                          zero_control_mean_return: -6788.651220527478
                        std: null
                        init_from:
                          path: /work/runs/s42/ars9-ra475kB-seed0
                          env_kwargs:
                            Ra: 47500.0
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
                          timesteps: 10000000
                          env_steps: 312500
                          wall_s: 1300.91
                          seed: 0
                          evaluation:
                            episodes: 8
                            seeds_from: 10000
                            env_kwargs:
                              Ra: 47500.0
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
                            mean_return: -411.61368339293404
                            std_return: 109.6300275682363
                            zero_control_mean_return: -3334.2022917801514
                          std: null
                          init_from:
                            path: /work/runs/s42/ars9-ra475kA-seed0
                            env_kwargs:
                              Ra: 47500.0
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
                            wall_s: 575.48
                            seed: 0
                            evaluation:
                              episodes: 8
                              seeds_from: 10000
                              env_kwargs:
                                Ra: 47500.0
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
                              mean_return: -490.4243469107896
                              std_return: 101.90875933271326
                              zero_control_mean_return: -3334.2022917801514
                            std: null
                            init_from:
                              path: RBCSuppress-v0/ars9-ra45k-seed2
                              env_kwargs:
                                Ra: 45000.0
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
                              timesteps: 10000000
                              env_steps: 312500
                              wall_s: 1193.65
                              seed: 2
                              evaluation:
                                episodes: 8
                                seeds_from: 10002
                                env_kwargs:
                                  Ra: 45000.0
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
                                mean_return: -331.0564944293583
                                std_return: 122.95378870454599
                                zero_control_mean_return: -3338.8714935351163
                              std: null
                              init_from:
                                path: /work/runs/s41/ars9-ra45kX-seed0
                                env_kwargs:
                                  Ra: 45000.0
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
                                timesteps: 10000000
                                env_steps: 312500
                                wall_s: 991.4
                                seed: 0
                                evaluation:
                                  episodes: 8
                                  seeds_from: 10000
                                  env_kwargs:
                                    Ra: 45000.0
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
                                  mean_return: -621.2589540407062
                                  std_return: 64.07690708074635
                                  zero_control_mean_return: -3339.1619783826172
                                std: null
                                init_from:
                                  path: /work/runs/s41/ars9-ra45kU-seed1
                                  env_kwargs:
                                    Ra: 45000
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
                                  wall_s: 514.94
                                  seed: 1
                                  evaluation:
                                    episodes: 8
                                    seeds_from: 10001
                                    env_kwargs:
                                      Ra: 45000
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
                                    mean_return: -710.0685436278582
                                    std_return: 70.30639726248896
                                    zero_control_mean_return: -3338.2160910740495
                                  std: null
                                  init_from:
                                    path: /work/runs/s41/ars9-ra45kT-seed1
                                    env_kwargs:
                                      Ra: 45000.0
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
                                    wall_s: 545.27
                                    seed: 1
                                    evaluation:
                                      episodes: 8
                                      seeds_from: 10001
                                      env_kwargs:
                                        Ra: 45000.0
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
                                      mean_return: -1054.5065030753613
                                      std_return: 248.50946689461463
                                      zero_control_mean_return: -3338.2160910740495
                                    std: null
                                    init_from:
                                      path: RBCSuppress-v0/ars9-ra40k-seed1
                                      env_kwargs:
                                        Ra: 40000.0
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
                                      wall_s: 493.31
                                      seed: 1
                                      evaluation:
                                        episodes: 8
                                        seeds_from: 10001
                                        env_kwargs:
                                          Ra: 40000.0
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
                                        mean_return: 779.9483782129537
                                        std_return: 53.33491689326918
                                        zero_control_mean_return: -3325.1264253342524
                                      std: null
                                      init_from:
                                        path: RBCSuppress-v0/ars9-ra30k-seed0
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
                                        timesteps: 5000000
                                        env_steps: 156250
                                        wall_s: 459.31
                                        seed: 0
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
                                        std: null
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
                      window:
                      - 1
                      - 5
                      symmetric:
                      - false
                      - true
seed: 0
train_env_seeds_from: 1000000
num_envs: 1
workers: 1
timesteps: 30000000
env_steps: 625000
config_file: baselines/configs/curriculum/RBCSuppress-v0-ars9w5s.yaml
wall_s: 1940.69
evaluation:
  episodes: 8
  seeds_from: 10000
  env_kwargs:
    Ra: 77500
    nx: 64
    nz: 33
    dt: 0.0004
    control_interval: 5
    episode_time: 2.4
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
    n_act: 48
    n_obs: 48
  mean_return: -3954.2219251841307
  std_return: 679.3428758306464
  zero_control_mean_return: -13736.302782777697
package_version: 0.2.0
provenance:
  flowenvs_version: 0.2.0
  git_commit: 7c7c09069f94e987f3aa203a7a3da0c3341c2a81
  python: 3.11.7
  platform: Linux-7.3.0-fc-v793-x86_64-with-glibc2.36
  numpy: 2.4.6
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  kernels: numba 0.68.1
command: 'baselines/train.py RBCSuppress-v0 --algo ars --config baselines/configs/curriculum/RBCSuppress-v0-ars9w5s.yaml
  --kw Ra=77500 --kw n_act=48 --kw n_obs=48 --kw episode_time=2.4 --init RBCSuppress-v0/ars48w5s-ra775kl-seed1
  --seed 0 --hp delta_std=0.005 --hp learning_rate={linear: [0.01, 0.001]} --timesteps
  30000000 --out /work/runs/s47/ars48w5s-ra775kl5-seed0'
