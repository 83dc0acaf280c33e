# The second stage of the curriculum of RBCSuppress-v0-ra15k.yaml: its learners continued at
# the same Ra and start with the quadratic reward, -(theta_rms / theta_rms(0))^2 per step (the
# growth of the perturbation energy relative to the start), in place of -(Nu - 1), which from
# rms theta 1e-4 cannot tell a slowly growing law from a stable one (the first stage's laws end
# at Nu - 1 of 1e-5, growing at 5-9 per diffusion time: a return of -0.001).
#
#   python baselines/train.py RBCSuppress-v0 --algo ppo --seed S \
#       --config baselines/configs/curriculum/RBCSuppress-v0-ra15k-energy.yaml \
#       --out results/RBCSuppress-v0/ppo-ra15k-energy-seedS     # after the first stage's command
#
# The observation and return statistics are those of the source, frozen (`training: false`),
# so that the policy's weights keep meaning the same gains in physical units throughout.
init_from: ../../../results/RBCSuppress-v0/ppo-ra15k-cur-seed{seed}
env_kwargs: {Ra: 15000.0, initial_state: modes, init_amplitude: 1.0e-4, reward: quadratic}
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
