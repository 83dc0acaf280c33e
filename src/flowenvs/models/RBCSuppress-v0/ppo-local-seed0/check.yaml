env_id: RBCSuppress-v0
env_kwargs:
  episode_time: 0.1
seed: 0
steps: 50
return: -45.77433779678927
final_metric: 1.4880388452013729
metric: Nu
