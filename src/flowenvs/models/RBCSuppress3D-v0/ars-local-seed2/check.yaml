env_id: RBCSuppress3D-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -31.1020401851757
final_metric: 1.063375946217071
metric: Nu
