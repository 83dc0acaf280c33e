env_id: RBCSuppress-v0
env_kwargs:
  Ra: 15000.0
  initial_state: modes
  init_amplitude: 0.01
  episode_time: 0.1
seed: 0
steps: 50
return: -0.9728160853825631
final_metric: 1.005517647054518
metric: Nu
