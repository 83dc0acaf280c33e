env_id: RBCSuppress3D-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -35.044299796682374
final_metric: 1.251134598660328
metric: Nu
