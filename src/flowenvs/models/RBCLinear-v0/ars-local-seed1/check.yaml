env_id: RBCLinear-v0
env_kwargs:
  episode_time: 0.05
seed: 0
steps: 25
return: -1015.9071493520152
final_metric: 1.0
metric: Nu
