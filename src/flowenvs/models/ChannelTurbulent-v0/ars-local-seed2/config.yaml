env_id: ChannelTurbulent-v0
env_kwargs:
  snapshots: train
  a_max: 0.04
  episode_time: 5.0
env_config:
  Re: 4200.0
  alpha: 2.353252924037298
  nx: 16
  ny: 65
  dt: 0.005
  scheme: sbdf2
  walls: both
  control_interval: 20
  episode_time: 5.0
  a_max: 0.04
  n_act: 16
  n_obs: 16
  observe_pressure: false
  initial_state: turbulent
  init_amplitude: 0.01
  reference_drag: 7.521087688120045
  max_cfl: 3.0
  obs_bound: 10000.0
  divergence_penalty: 10.0
  linear: false
  reward: power
  control_penalty: 1.0
  max_energy_ratio: 10000.0
  beta: 7.853981633974483
  nz: 16
  box: minimal
  plane_y_plus: 15.0
  snapshots: train
algo: ars
policy: LinearPolicy
hyperparams:
  delta_std: 0.05
  learning_rate: 0.05
  n_delta: 4
  n_top: 2
  policy: LinearPolicy
  zero_policy: true
vecnormalize:
  gamma: 0.99
  norm_obs: true
  norm_reward: false
multiagent:
  history: 1
  local_weight: 0.0
  window: 1
common_starts: true
seed: 2
train_env_seeds_from: 1002000
num_envs: 1
workers: 1
timesteps: 4000000
env_steps: 7812
config_file: /work/runs/crn/ChannelTurbulent-v0.yaml
wall_s: 1528.57
evaluation:
  episodes: 8
  seeds_from: 10002
  env_kwargs:
    snapshots: test
    a_max: 0.04
    episode_time: 5.0
  mean_return: -1.0770839990073
  std_return: 3.5962110394003433
  zero_control_mean_return: -1.6400165745768618
package_version: 0.2.0
provenance:
  flowenvs_version: 0.2.0
  git_commit: fe868f7f762dc3f9e8ab54c85b6d96555f222520
  python: 3.11.7
  platform: Linux-6.18.44-fc-v4990-x86_64-with-glibc2.36
  numpy: 2.4.6
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
command: baselines/train.py ChannelTurbulent-v0 --algo ars --seed 2 --config /work/runs/crn/ChannelTurbulent-v0.yaml
  --out /work/runs/crn/s2
