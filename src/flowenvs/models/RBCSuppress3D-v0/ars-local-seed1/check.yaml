env_id: RBCSuppress3D-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -31.937279776805752
final_metric: 1.0942522756263222
metric: Nu
