# Hyperparameters of baselines/train.py for ChannelDrag-v0 (2D channel DNS, net power
# saving reward).  Layout: see RBCLinear-v0.yaml.
#
# PPO: a shared local policy (docs/learners.md): each of the 2 x 32 wall points is an
# agent that reads the streamwise wall shear at its own point and the 2 points either side
# (window 5; the upper wall seen mirrored) and sets its own wall velocity.  Untuned, and
# the task is hard for any feedback law: the default start is laminar flow (the
# perturbation is zero, so a law of the shear perturbation acts only on what its own
# exploration made), and the reward is the net power saving, 0 without control; the
# travelling wave (an open-loop forcing) loses net power at these settings.  A learner
# that learns to stay quiet scores about 0.  Episodes are 1000 env steps (100 h/U_c).
# Found (seed 0, 2e6 SB3 steps = 3.1e4 env steps, 313 s): the training returns rose from
# about -780 (the exploration noise costs actuation power) to -440, and the deterministic
# policy returns 1.6e-13 on held-out starts, the same as zero control: it learnt to do
# nothing, which at these settings beats the travelling wave (-263).
env_kwargs: {}
num_envs: 4
vecnormalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0}

ppo:
  timesteps: 2000000
  multiagent: {window: 5, history: 1, local_weight: 0.0}
  policy: MlpPolicy
  n_steps: 200
  batch_size: 6400
  n_epochs: 5
  learning_rate: 1.0e-3
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {log_std_init: -1.0, net_arch: {pi: [], vf: [64, 64]}}

sac:
  timesteps: 100000
  num_envs: 2
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 100000
  learning_starts: 2000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: {log_std_init: -1.0, net_arch: [128, 128]}

td3:
  timesteps: 100000
  num_envs: 2
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 100000
  learning_starts: 2000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  action_noise: {type: normal, sigma: 0.1}
  policy_kwargs: {net_arch: [128, 128]}
