env_id: RBCSuppress-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -39.261581940033956
final_metric: 1.174197738869995
metric: Nu
