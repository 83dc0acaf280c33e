env_id: RBCLinear-v0
env_kwargs:
  episode_time: 0.05
seed: 0
steps: 25
return: -1008.9876675031929
final_metric: 1.0
metric: Nu
