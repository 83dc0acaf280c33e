# ARS stages of the nine-plane learners along Ra (docs/learners.md, "A reward on the logarithm of
# the perturbation"): the local linear law of a shipped nine-plane learner (PPO or ARS; a linear
# PPO actor becomes ARS's LinearPolicy with a bias) searched on at a higher Ra from small
# perturbations of the conduction state (rms theta 1e-4), with the log-quadratic reward, so that
# every episode reads the law's growth or decay rate at that Ra.
#
# The 4e4 stage, shipped as RBCSuppress-v0/ars9-ra40k-seed1 (this file as it is, 5e6 SB3 steps,
# about 8 minutes; all three training seeds stable at 4e4):
#
#   python baselines/train.py RBCSuppress-v0 --algo ars --seed S \
#       --config baselines/configs/curriculum/RBCSuppress-v0-ars9.yaml --out results/RBCSuppress-v0/ars9-ra40k-seedS
#
# A further stage: --kw Ra=... and --init DIR (the law to continue). The earlier stages
# (ars9-ra22k-seed2 from ppo9-ra20k-seed2, ars9-ra25k-seed2, ars9-ra30k-seed0) searched with
# learning_rate 0.1 and delta_std 0.05, recorded in their config.yaml; from a law that is already
# stable those steps walk off it (the 3.5e4 stage, docs/learners.md), these smaller ones do not.
#
# The observation statistics are the source's, frozen (`training: false`), so that the weights
# keep meaning the same gains in physical units.
init_from: ../../../src/flowenvs/models/RBCSuppress-v0/ars9-ra30k-seed0
env_kwargs: {Ra: 40000.0, nx: 64, nz: 33, dt: 4.0e-4, control_interval: 5, episode_time: 0.6, initial_state: modes,
             init_amplitude: 1.0e-4, reward: log_quadratic, control_penalty: 0.0,
             sensor_heights: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]}
ars:
  timesteps: 5000000
  num_envs: 1
  multiagent: {window: 1, history: 1, local_weight: 0.0}
  vecnormalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0, training: false}
  common_starts: true
  policy: LinearPolicy
  policy_kwargs: {with_bias: true}
  n_delta: 8
  n_top: 4
  delta_std: 0.02
  learning_rate: 0.02
  zero_policy: false
