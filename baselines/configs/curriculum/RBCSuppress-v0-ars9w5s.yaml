# The nine-plane learners with a mirror-symmetric sensor window of 5 points (docs/learners.md,
# "A mirror-symmetric window"): ARS over a shared local linear law of the own readings of the nine
# planes and of the means of the pairs of points one and two away (27 weights and a bias;
# multiagent: {window: 5, symmetric: true}): a symmetric stencil of five points per plane, whose
# gains on the modes exp(i k x) are real and may change sign once more across the wavenumbers
# than window 3's.
#
# It starts from the shipped symmetric window-3 law of 7.5e4, `ars9w3s-ra75kb-seed2` (init_from
# into a wider symmetric window: baselines/train.py, _symmetric_fold; its stencil with zeros two
# points away), at 7.75e4, where that law grows at +23.2 per diffusion time:
#
#   python baselines/train.py RBCSuppress-v0 --algo ars --seed S \
#       --config baselines/configs/curriculum/RBCSuppress-v0-ars9w5s.yaml --out OUT
#
# (1e7 SB3 steps, about 20 minutes each for three seeds side by side on two cores); a further
# stage: --kw Ra=... --init DIR (a results folder, or a shipped model RBCSuppress-v0/NAME).
init_from: ../../../src/flowenvs/models/RBCSuppress-v0/ars9w3s-ra75kb-seed2
env_kwargs: {Ra: 77500.0, nx: 64, nz: 33, dt: 4.0e-4, control_interval: 5, episode_time: 1.2, initial_state: modes,
             init_amplitude: 1.0e-4, reward: log_quadratic, control_penalty: 0.0,
             sensor_heights: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]}
ars:
  timesteps: 10000000
  num_envs: 1
  multiagent: {window: 5, history: 1, local_weight: 0.0, symmetric: true}
  vecnormalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0, training: false}
  common_starts: true
  policy: LinearPolicy
  policy_kwargs: {with_bias: true}
  n_delta: 8
  n_top: 4
  delta_std: 0.02
  learning_rate: {linear: [0.04, 0.004]}
  zero_policy: false
