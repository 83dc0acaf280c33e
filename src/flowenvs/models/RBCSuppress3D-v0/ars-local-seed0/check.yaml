env_id: RBCSuppress3D-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -41.105877360275116
final_metric: 1.5853487712089571
metric: Nu
