# Hyperparameters of baselines/train.py for ChannelTurbulent-v0 (turbulent minimal channel,
# Re_tau 180, net power saving against the uncontrolled turbulent drag).  Layout: see
# RBCLinear-v0.yaml.
#
# Episodes are 150 env steps (15 h/U_c); the env does about 7 env steps/s on 2 cores
# (16 x 65 x 16, 20 solver steps per env step).  Rewards are O(1e-2) per step (0 on average
# without control; opposition control earns the drag reduction minus its small actuation
# power).  The observation is (6, 16, 16): wall-shear fluctuations du/dy, dw/dy at both
# walls and v on the y+ = 15 planes; the action (2, 16, 16).  Training starts come from the
# "train" snapshots; train.py evaluates on the "test" ones (disjoint stretches of the stored
# run), so no evaluation flow was seen in training.
#
# PPO and ARS train one linear law shared by the 512 wall points of a member (multiagent,
# window 1: du/dy', dw/dy, v(y+ 15) at the agent's own point; opposition control is in this
# class).  Results (docs/learners.md, "The turbulent channel", 2026-12-21): PPO
# seed 0 at 1e6 SB3 steps ended with noise-level gains (held-out return -0.86 +- 6.4 against
# zero control -4.74); ARS seeds 0-2 at 3.2e6 SB3 steps (about 66 min each) ended at -3.7,
# -122, -126 against zero -1.3 to -2.0 on 5 h/U_c held-out episodes (seeds 1 and 2 diverge
# the DNS: a saturated wall pattern kills this plant within about 1 h/U_c at any dt).  An
# exploratory ARS run (lr 0.03, 2 members, 2e6 steps) reached +1.66 against -1.34, above
# opposition control's -0.23 on the same starts.  At a_max 0.04 without common starts (2e6
# steps, about 11 min): seed 0 +0.05 against -1.34 (an opposition-like law), seeds 1 and 2
# -4.2 and -15.9 against -2.0 and -1.6 (no learning).  The `ars` section below (common
# starts, 4e6 steps): one seed of three learns, one partly, one fails; the three are shipped.
# The SAC and TD3 sections are untuned starting points (whole observation to whole action).
env_kwargs: {snapshots: train}
num_envs: 2
vecnormalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0}

ppo:
  timesteps: 5000000
  multiagent: {window: 1, history: 1, local_weight: 0.5}
  policy: MlpPolicy
  n_steps: 50
  batch_size: 5120
  n_epochs: 5
  learning_rate: 1.0e-3
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {log_std_init: -2.5, net_arch: {pi: [], vf: [64, 64]}}

sac:
  timesteps: 25000
  num_envs: 2
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 50000
  learning_starts: 1500
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: {log_std_init: -1.5, net_arch: [256, 256]}

td3:
  timesteps: 25000
  num_envs: 2
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 50000
  learning_starts: 1500
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  action_noise: {type: normal, sigma: 0.1}
  policy_kwargs: {net_arch: [256, 256]}

# ARS: 8 candidates of one 5 h/U_c episode per update (the candidate's return is one
# member's: sb3-contrib counts the episode of the last agent of the stacked env; with
# local_weight 0 that is the whole channel's net saving), trained at a_max 0.04 (about twice
# the rms of v on the detection plane): at the env's default 0.1 the saturated candidates
# diverge the DNS (see above).  common_starts: the 8 candidates of one update start from the
# same flow (common random numbers; train.py), so the differences of their returns come from
# the candidates, not from the starts.  4e6 SB3 steps = 7812 plant steps, 20 updates, about
# 25 min alone on one core (47 min with two runs side by side).  Seeds 0, 1, 2 (2026-12-21):
# held-out +1.92 (seed 1) against zero -1.34 and opposition at a_max 0.04 -0.14 on the same
# starts; seed 2 -1.08 against zero -1.64; seed 0 -64.9 (docs/learners.md).
ars:
  timesteps: 4000000
  num_envs: 1
  env_kwargs: {snapshots: train, episode_time: 5.0, a_max: 0.04}
  multiagent: {window: 1, history: 1, local_weight: 0.0}
  vecnormalize: {norm_obs: true, norm_reward: false}
  common_starts: true
  policy: LinearPolicy
  n_delta: 4
  n_top: 2
  delta_std: 0.05
  learning_rate: 0.05
  zero_policy: true
