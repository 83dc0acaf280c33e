# Hyperparameters of baselines/train.py for RBCSuppress3D-v0 (3D DNS, Nusselt reward).
# Layout: see RBCLinear-v0.yaml.
#
# PPO: the shared local linear law of RBCSuppress-v0.yaml (see its comments and
# docs/learners.md), here with 16 x 16 = 256 agents per member (one per heater point), each
# reading theta at its own (x, y) on the three planes.  4 members x 256 agents = 1024 SB3
# rows per plant step; 1.2e7 SB3 steps = 4.7e4 env steps.  Rollouts of 25 steps (25600
# samples, as the 2D config's 100 x 256) give enough PPO updates: with 100-step rollouts
# (102400 samples, 78 updates in 8e6 steps) the learner ended at -459, worse than zero
# control (-418).  The static law with K = (10, 30, 12) returns -36 here (LQG -46); this
# config's learner (seed 0) returns -204.5 on held-out starts (gains (2.4, 11.8, 1.2)).
# Discount 0.99 with 2.4e7 steps did worse: -283 (seed 0), -244 (seed 1).  The plant: about 110 env steps/s
# for a vector env of 4 members at the defaults (nx = ny = 16, nz = 25).
# SAC and TD3: untuned single-agent starting points (the (3, 16, 16) observation and
# (16, 16) action flattened by the MlpPolicy: 768 inputs, 256 outputs).
env_kwargs: {}
num_envs: 4
vecnormalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0}

ppo:
  timesteps: 12000000
  multiagent: {window: 1, history: 1, local_weight: 0.0}
  policy: MlpPolicy
  n_steps: 25
  batch_size: 3200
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
  learning_starts: 3000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: {log_std_init: -1.0, net_arch: [256, 256]}

td3:
  timesteps: 100000
  num_envs: 2
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 100000
  learning_starts: 3000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  action_noise: {type: normal, sigma: 0.1}
  policy_kwargs: {net_arch: [256, 256]}

# ARS (sb3-contrib) over the same shared local linear law (3 gains, no bias: LinearPolicy),
# one member (256 agents per plant step), the 2 x 8 candidates of an update from common
# starts (`common_starts`: the same roll phase for all of them), rewards unnormalised (ARS
# ranks returns), observations normalised.  4e7 SB3 steps = 1.56e5 env steps = 33 updates of
# 16 episodes: 2264 s (seed 0, beside other jobs), 4239 s and 4209 s (seeds 1, 2, run together
# beside two other jobs on the 2 cores).
# Held-out returns (8 starts): -39.8 +- 0.8, -45.0 +- 0.4, -32.0 +- 0.05 for training seeds
# 0, 1, 2 (zero -418, LQG -45, the static law (10, 30, 12) -36).  At half the budget (2e7
# steps, 17 updates, the shipped models of 2026-12-23; the first 17 updates of these runs are
# those, step for step): -219.1, -33.3, -53.5 (seed 1 was better there than at the end).
# Learning rate 0.1: with 0.03 (seed 0) the gains grew about a third as fast (normalised
# weights (-0.30, -0.68, -0.17) after the budget, return -160.6), since the law that holds
# the rolls needs weights of about 1-1.5 from the zero start.
ars:
  timesteps: 40000000
  num_envs: 1
  multiagent: {window: 1, history: 1, local_weight: 0.0}
  vecnormalize: {norm_obs: true, norm_reward: false}
  common_starts: true
  policy: LinearPolicy
  n_delta: 8
  n_top: 4
  delta_std: 0.05
  learning_rate: 0.1
  zero_policy: true
