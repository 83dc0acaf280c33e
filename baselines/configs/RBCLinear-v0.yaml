# Hyperparameters of baselines/train.py for RBCLinear-v0 (the linear twin, quadratic reward).
#
# Layout (every config): top-level defaults (env_kwargs, num_envs, vecnormalize), then one
# section per algorithm.  In a section, `timesteps`, `num_envs`, `vecnormalize` and
# `env_kwargs` override the defaults; every other key goes to the SB3 constructor
# (policy_kwargs.activation_fn by name: tanh, relu, elu, leaky_relu; TD3/SAC
# action_noise as {type: normal|ornstein_uhlenbeck, sigma: S}; learning_rate, clip_range and
# ARS's delta_std also as {linear: [start, end]}, a schedule over training).  `vecnormalize: false`
# trains without it; its `gamma` defaults to the algorithm's.  `init_from: DIR` (top level
# or in a section; relative to this file, `{seed}` replaced by the training seed) starts
# the policy and its normalisation statistics from an earlier run (train.py's warm_start).
#
# PPO is tuned (seeds 0-2 at 30k steps: mean return 0.42-0.63 times that of zero control
# on held-out initial states, about 15-25 s on 2 busy cores; LQG: 0.27).  The small
# exploration noise (log_std_init -2, i.e. std 0.14 = theta_c 0.2) matters: the plant is
# unstable, and the default std 1 mostly drives the growing mode.  A discount of 0.95
# (horizon of 20 steps = 0.04 diffusion times, about 3 e-folding times of the mode) and
# reward normalisation tame the exponentially growing costs.  SAC and TD3: untuned
# starting points.
env_kwargs: {}
num_envs: 8
vecnormalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0}

ppo:
  timesteps: 30000
  policy: MlpPolicy
  n_steps: 64
  batch_size: 128
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.95
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {log_std_init: -2.0, net_arch: [64, 64]}

sac:
  timesteps: 20000
  num_envs: 4
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.95
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: {log_std_init: -2.0, net_arch: [64, 64]}

td3:
  timesteps: 20000
  num_envs: 4
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.95
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  action_noise: {type: normal, sigma: 0.1}
  policy_kwargs: {net_arch: [64, 64]}

# ARS (sb3-contrib's augmented random search) on the shared local view (as the convection
# DNS config: every actuator point an agent reading theta at its own x on the three planes,
# one linear law for all): the search is over 3 gains and a bias, in parameter space.  It
# gets close to the LQG where PPO does not: the cost over the gains of a static law is not
# convex (docs/learners.md: from zero gains, raising the mid-plane gain alone first makes
# things worse), a valley that the local policy gradient of PPO follows into a poorer law,
# while ARS's parameter perturbations step over it.  ARS on the whole observation (a 12 x
# 4 linear map, n_delta 16, n_top 8, 1e6 steps): -1515 +- 340 over 8 held-out states (the
# law is not shift-equivariant, so the phases of the start matter).  The local law: -1009
# (seed 0; LQG -1255) after 8e6 SB3 steps = 2.5e5 env steps (4 agents x 8 members per
# plant step), about 6 minutes.  Rewards unnormalised (ARS ranks returns), observations
# normalised.
ars:
  timesteps: 8000000
  multiagent: {window: 1, history: 1, local_weight: 0.0}
  vecnormalize: {norm_obs: true, norm_reward: false}
  policy: LinearPolicy
  n_delta: 8
  n_top: 4
  delta_std: 0.05
  learning_rate: 0.03
  zero_policy: true
