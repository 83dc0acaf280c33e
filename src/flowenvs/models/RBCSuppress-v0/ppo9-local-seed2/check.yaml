env_id: RBCSuppress-v0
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
  episode_time: 0.1
seed: 0
steps: 50
return: -47.30343277742955
final_metric: 1.6249600821258108
metric: Nu
