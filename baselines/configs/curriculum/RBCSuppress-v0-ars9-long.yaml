# The 4.75e4 stage of the nine-plane learners (docs/learners.md, "A reward on the logarithm of the
# perturbation"): ARS over the local linear law as in RBCSuppress-v0-ars9.yaml, with episodes of
# 1.2 diffusion times (twice as long: the return reads the slow mode's growth rate more and the
# start's transient less) and a learning rate falling linearly from 0.1 to 0.01 over the run
# (large steps away from the source law, small ones near the optimum; train.py's {linear: [start, end]}).
#
# The shipped RBCSuppress-v0/ars9-ra475k-seed2 is the third round from ars9-ra45k-seed2 (+6.8 per
# diffusion time at 4.75e4): two rounds with the 0.6-long episodes and a rate falling from 0.06 to
# 0.006 (5e6 SB3 steps with 8 directions, then 1e7 with 16, each from training seed 0 of the last:
# +2.7, then +2.0) and then this file's settings from that law (1e7 SB3 steps, about 17 minutes,
# three side by side), training seed 2: -8.9 at 4.75e4 and -3.8 at 5e4 (seeds 0 and 1: -4.9, +4.4).
#
#   python baselines/train.py RBCSuppress-v0 --algo ars --seed S \
#       --config baselines/configs/curriculum/RBCSuppress-v0-ars9-long.yaml --init DIR --out OUT
#
# (without --init it starts from ars9-ra45k-seed2, the first of those rounds' source). A further
# stage: --kw Ra=... and --init DIR; the shipped ars9-ra525k-seed0 is one round of this file with
# --kw Ra=52500 --init src/flowenvs/models/RBCSuppress-v0/ars9-ra475k-seed2, training seed 0
# (-4.3 at 5.25e4; seeds 1 and 2 +3.0, +2.2).
init_from: ../../../src/flowenvs/models/RBCSuppress-v0/ars9-ra45k-seed2
env_kwargs: {Ra: 47500.0, nx: 64, nz: 33, dt: 4.0e-4, control_interval: 5, episode_time: 1.2, initial_state: modes,
             init_amplitude: 1.0e-4, reward: log_quadratic, control_penalty: 0.0,
             sensor_heights: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]}
ars:
  timesteps: 10000000
  num_envs: 1
  multiagent: {window: 1, history: 1, local_weight: 0.0}
  vecnormalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0, training: false}
  common_starts: true
  policy: LinearPolicy
  policy_kwargs: {with_bias: true}
  n_delta: 8
  n_top: 4
  delta_std: 0.02
  learning_rate: {linear: [0.1, 0.01]}
  zero_policy: false
