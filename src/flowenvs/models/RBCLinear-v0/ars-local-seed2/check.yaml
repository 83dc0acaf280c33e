env_id: RBCLinear-v0
env_kwargs:
  episode_time: 0.05
seed: 0
steps: 25
return: -1041.1484653425362
final_metric: 1.0
metric: Nu
