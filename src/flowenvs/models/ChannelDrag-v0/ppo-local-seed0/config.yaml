env_id: ChannelDrag-v0
env_kwargs: {}
env_config:
  Re: 2000.0
  alpha: 0.5
  nx: 32
  ny: 65
  dt: 0.005
  scheme: sbdf2
  walls: both
  control_interval: 20
  episode_time: 100.0
  a_max: 0.25
  n_act: 32
  n_obs: 32
  observe_pressure: false
  initial_state: laminar
  init_amplitude: 0.01
  reference_drag: 2.0
  max_cfl: 3.0
  obs_bound: 10000.0
  divergence_penalty: 10.0
  linear: false
  reward: power
  control_penalty: 1.0
  max_energy_ratio: 10000.0
algo: ppo
policy: MlpPolicy
hyperparams:
  policy: MlpPolicy
  n_steps: 200
  batch_size: 6400
  n_epochs: 5
  learning_rate: 0.001
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    log_std_init: -1.0
    net_arch:
      pi: []
      vf:
      - 64
      - 64
vecnormalize:
  gamma: 0.98
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
multiagent:
  window: 5
  history: 1
  local_weight: 0.0
seed: 0
train_env_seeds_from: 1000000
num_envs: 4
workers: 1
timesteps: 2000000
env_steps: 31250
config_file: /work/main/baselines/configs/ChannelDrag-v0.yaml
wall_s: 312.89
evaluation:
  episodes: 2
  seeds_from: 10000
  mean_return: 1.6263032587282567e-13
  std_return: 0.0
  zero_control_mean_return: 1.6263032587282567e-13
package_version: 0.2.0
provenance:
  flowenvs_version: 0.2.0
  git_commit: fe1e359249dd9bbee09e9e785376f4356fc3f29c
  python: 3.11.7
  platform: Linux-6.18.44-fc-v2633-x86_64-with-glibc2.36
  numpy: 2.4.6
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
command: baselines/train.py ChannelDrag-v0 --seed 0 --out results/ChannelDrag-v0/ppo-local-seed0
  --eval-episodes 2
