env_id: RBCSuppress3D-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -33.914153881434366
final_metric: 1.2479256323084789
metric: Nu
