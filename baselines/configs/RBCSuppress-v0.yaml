# Hyperparameters of baselines/train.py for RBCSuppress-v0 (2D DNS, Nusselt reward).
# Layout: see RBCLinear-v0.yaml.
#
# PPO trains ONE policy shared by every actuator point (`multiagent`: the invariant
# multi-agent setup of Vignon et al. 2023, here through flowenvs.envs.sb3.SharedPolicyVecEnv):
# each of the 32 points of the heater is an agent that sees theta at its own x on the three
# sensor planes (window 1, no history: 3 numbers) and sets its own theta_c; one plant step
# gives 32 samples, and the policy is shift-equivariant by construction.  The policy is
# LINEAR (net_arch pi: []; the value net has two layers): a local static law
# theta_c(x) = -(K1 theta(x, 0.2) + K2 theta(x, 0.5) + K3 theta(x, 0.8)), saturated by the
# action clip.  Why this works: on the exact linear twin such a law with
# K ~ (10, 30, 12) stabilises every wavenumber k = 1..7 at Ra = 1e4 (closed-loop spectral
# radius about 0.9), and in the DNS it brings the rolls to conduction (return -46, LQG -65).
# The search space is then 3 gains and a bias.
#
# What did not work (seed 0, 8 members, held-out deterministic return; zero control -479,
# LQG -65; docs/learners.md has the table): the whole-period window (33 points) x 2 frames
# with a [64, 64] MLP: -339 at 8e6 SB3 steps with local_weight 0.5 (peak -280, then worse),
# -258 at 6e6 with local_weight 0; history 3 and gamma 0.95: about -330; window 1, history 2
# with a [64, 64] MLP: training returns -195 to -257 at 3e6-5e6 steps, not converged.
#
# Budget: 1e7 SB3 steps = 3.1e5 env steps (8 members x 32 agents per plant step), about
# 12 minutes on 2 cores shared by three such runs.  Discount 0.99: a horizon of 100 env
# steps = 0.2 diffusion times (the fastest mode e-folds in 0.014).  With 0.98 and 4e6 steps
# the learned law (K = (5.0, 15.7, 3.5)) already cost less than the LQG (0.91-0.97 of it)
# but left a weak convection, Nu - 1 = 0.08-0.11 at the end; the longer horizon and budget
# give K of about (7-9, 22-27, 5-10) and conduction.  Exploration std exp(-1) = 0.37
# (theta_c std 0.55).
env_kwargs: {}
num_envs: 8
vecnormalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0}

ppo:
  timesteps: 10000000
  multiagent: {window: 1, history: 1, local_weight: 0.0}
  policy: MlpPolicy
  n_steps: 100
  batch_size: 3200
  n_epochs: 5
  learning_rate: 1.0e-3
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {log_std_init: -1.0, net_arch: {pi: [], vf: [64, 64]}}

# Single-agent SAC and TD3 (the whole observation to the whole action): untuned starting
# points.  The single-agent PPO section this file had before (an MLP [128, 128] from the
# 96 readings to the 32 actions, log_std_init -1, gamma 0.99) did not learn: -483 after
# 48k steps.
sac:
  timesteps: 200000
  num_envs: 4
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 3000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: {log_std_init: -1.0, net_arch: [128, 128]}

td3:
  timesteps: 200000
  num_envs: 4
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 3000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  action_noise: {type: normal, sigma: 0.1}
  policy_kwargs: {net_arch: [128, 128]}
