env_id: ChannelTurbulent-v0
env_kwargs:
  snapshots: train
  a_max: 0.04
  episode_time: 1.0
seed: 0
steps: 10
return: 1.6684361790146565
final_metric: 6.187657169508845
metric: drag
