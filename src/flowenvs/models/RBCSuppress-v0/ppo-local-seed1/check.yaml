env_id: RBCSuppress-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -40.6929477857502
final_metric: 1.1490878558012834
metric: Nu
