env_id: RBCSuppress3D-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -32.260984728293394
final_metric: 1.103356535154143
metric: Nu
