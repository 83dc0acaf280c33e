# A curriculum in Ra for RBCSuppress-v0: the shipped learner of the same seed (trained at
# Ra 1e4 from the rolls, baselines/configs/RBCSuppress-v0.yaml) continued at Ra 1.5e4 from
# small perturbations of the conduction state (rms theta 1e-4), where the learners' class
# (one linear law shared by the 32 actuator points) holds conduction at its linear optimum
# (docs/onset-map.md) but learners started from scratch did not find it (PPO from the rolls,
# ARS from small perturbations: docs/learners.md).
#
#   python baselines/train.py RBCSuppress-v0 --algo ppo --seed S \
#       --config baselines/configs/curriculum/RBCSuppress-v0-ra15k.yaml --out results/RBCSuppress-v0/ppo-ra15k-cur-seedS
#
# Stage 1 (this file as it is, 1e7 SB3 steps, about 17 minutes) moves every seed towards the
# stable gains but leaves them growing slowly (2-4 per diffusion time at 1.5e4, which from rms
# 1e-4 costs a return of only -0.001) and its exploration collapsed (action std 0.003-0.014).
# Stage 2, the shipped `ppo-ra15k-seedS`: the same file from larger starts, the exploration
# restarted at the 1e4 sources' std:
#
#   python baselines/train.py RBCSuppress-v0 --algo ppo --seed S \
#       --config baselines/configs/curriculum/RBCSuppress-v0-ra15k.yaml --kw init_amplitude=1e-2 \
#       --init "results/RBCSuppress-v0/ppo-ra15k-cur-seed{seed}" --init-std 0.06 --out results/RBCSuppress-v0/ppo-ra15k-seedS
#
# Seeds 0 and 2 then hold conduction at 1.5e4 (linearly stable, -1.1 and -1.0 per diffusion
# time); seed 1, from the one 1e4 learner unstable at 1e4 itself, does not (docs/learners.md).
#
# The observation and return statistics are those of the source, frozen (`training: false`),
# so that the policy's weights keep meaning the same gains in physical units throughout.
init_from: ../../../src/flowenvs/models/RBCSuppress-v0/ppo-local-seed{seed}
env_kwargs: {Ra: 15000.0, initial_state: modes, init_amplitude: 1.0e-4}
num_envs: 8
vecnormalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0, training: false}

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
