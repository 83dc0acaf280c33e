env_id: RBCSuppress-v0
env_kwargs:
  Ra: 77500
  nx: 64
  nz: 33
  dt: 0.0004
  control_interval: 5
  episode_time: 0.1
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
seed: 0
steps: 50
return: -153.51389771052217
final_metric: 1.0000211634673075
metric: Nu
