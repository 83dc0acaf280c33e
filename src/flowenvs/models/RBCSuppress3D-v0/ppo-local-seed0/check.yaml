env_id: RBCSuppress3D-v0
env_kwargs:
  episode_time: 0.03
seed: 0
steps: 15
return: -17.87565461258347
final_metric: 2.0392968487583754
metric: Nu
