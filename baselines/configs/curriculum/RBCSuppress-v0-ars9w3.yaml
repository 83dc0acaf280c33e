# The nine-plane learners with a sensor window of 3 points (docs/learners.md, "A wider window"):
# ARS over a shared local linear law that reads the nine planes at its own point and at the two
# next sensor points (27 weights and a bias), so that its gains can differ between wavenumbers
# (sum_o K_o exp(i k o dx) on the mode exp(i k x)) where the window-1 law's are the same at every k.
# The window-1 class stops near 5.5e4: the linear design from the shipped 5.25e4 law reaches -0.8
# per diffusion time there, +6.5 at 5.75e4 (ProportionalController.local_design).
#
# It starts from the shipped window-1 law of 5.25e4 (init_from across windows: its weights at the
# window's centre, zeros beside, so the first candidates are that law and its neighbours):
#
#   python baselines/train.py RBCSuppress-v0 --algo ars --seed S \
#       --config baselines/configs/curriculum/RBCSuppress-v0-ars9w3.yaml --out OUT
#
# (1e7 SB3 steps, some 32 updates, about 25 minutes for three seeds side by side on two cores);
# a further stage: --kw Ra=... --init DIR.
init_from: ../../../src/flowenvs/models/RBCSuppress-v0/ars9-ra525k-seed0
env_kwargs: {Ra: 55000.0, nx: 64, nz: 33, dt: 4.0e-4, control_interval: 5, episode_time: 1.2, initial_state: modes,
             init_amplitude: 1.0e-4, reward: log_quadratic, control_penalty: 0.0,
             sensor_heights: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]}
ars:
  timesteps: 10000000
  num_envs: 1
  multiagent: {window: 3, history: 1, local_weight: 0.0}
  vecnormalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0, training: false}
  common_starts: true
  policy: LinearPolicy
  policy_kwargs: {with_bias: true}
  n_delta: 8
  n_top: 4
  delta_std: 0.02
  learning_rate: {linear: [0.04, 0.004]}
  zero_policy: false
