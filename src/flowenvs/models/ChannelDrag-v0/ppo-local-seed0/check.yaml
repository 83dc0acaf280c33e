env_id: ChannelDrag-v0
env_kwargs:
  initial_state: perturbed
  episode_time: 5.0
seed: 0
steps: 50
return: -0.023701117913535432
final_metric: 2.0061489244454505
metric: drag
