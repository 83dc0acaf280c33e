env_id: RBCSuppress-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -39.49920197527853
final_metric: 1.188995393384803
metric: Nu
