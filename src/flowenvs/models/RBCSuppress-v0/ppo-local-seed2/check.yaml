env_id: RBCSuppress-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -43.25032213950977
final_metric: 1.3004272286844534
metric: Nu
