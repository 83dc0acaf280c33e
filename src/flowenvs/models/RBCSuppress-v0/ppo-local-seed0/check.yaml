env_id: RBCSuppress-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -38.053808123071285
final_metric: 1.1523141888672106
metric: Nu
