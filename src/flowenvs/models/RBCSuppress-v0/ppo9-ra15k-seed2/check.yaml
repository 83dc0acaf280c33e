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
  episode_time: 0.1
seed: 0
steps: 50
return: -1.3311466874570024
final_metric: 1.001124372972731
metric: Nu
