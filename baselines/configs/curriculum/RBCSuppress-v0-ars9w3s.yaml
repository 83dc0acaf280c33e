# The nine-plane learners with a mirror-symmetric sensor window of 3 points (docs/learners.md,
# "A mirror-symmetric window"): ARS over a shared local linear law of the own readings of the nine
# planes and of the means of the two neighbours' (18 weights and a bias; multiagent: symmetric), so
# that the law is the same seen in a mirror, as the convection between isothermal walls is: a
# stencil symmetric about the point, with real gains at every wavenumber.  The window-3 laws
# learned without that constraint carry a part that a mirror reverses; their instabilities beyond
# the Ra they trained at are travelling (complex) modes: the shipped 6.5e4 law grows at +12.5 per
# diffusion time at 7e4, its symmetric part decays there (-5.1).
#
# It starts from the shipped window-3 law of 6.5e4, folded to its symmetric part (init_from into a
# symmetric window: baselines/train.py, _symmetric_fold; a window-1 source goes in as itself):
#
#   python baselines/train.py RBCSuppress-v0 --algo ars --seed S \
#       --config baselines/configs/curriculum/RBCSuppress-v0-ars9w3s.yaml --out OUT
#
# (1e7 SB3 steps, about 20 minutes for three seeds side by side on two cores); a further stage:
# --kw Ra=... --init DIR.
init_from: ../../../src/flowenvs/models/RBCSuppress-v0/ars9w3-ra65k-seed2
env_kwargs: {Ra: 70000.0, nx: 64, nz: 33, dt: 4.0e-4, control_interval: 5, episode_time: 1.2, initial_state: modes,
             init_amplitude: 1.0e-4, reward: log_quadratic, control_penalty: 0.0,
             sensor_heights: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]}
ars:
  timesteps: 10000000
  num_envs: 1
  multiagent: {window: 3, history: 1, local_weight: 0.0, symmetric: true}
  vecnormalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0, training: false}
  common_starts: true
  policy: LinearPolicy
  policy_kwargs: {with_bias: true}
  n_delta: 8
  n_top: 4
  delta_std: 0.02
  learning_rate: {linear: [0.04, 0.004]}
  zero_policy: false
