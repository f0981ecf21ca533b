# IPPO on a flat MLP, the labelled row ppo_mlp (sb3-swarm train --algo ppo): SB3's PPO
# exactly as zoo_configs/ppo.yml was before it took the per-task encoder
# (sb3_swarm/common/features_extractor.py), so that Table I shows what the encoder changes.
#
# IPPO: SB3's PPO as parameter-shared independent learners (discrete actions = task index).
#
# Units as in SB3: n_timesteps counts timesteps = robot transitions; n_steps is per sub-env,
# so one rollout is n_steps x N x n_envs transitions (n_steps: 150 = one full episode);
# batch_size counts transitions. n_envs is the number of swarm copies.
# The 2 x 128 networks follow the paper's sizes; everything else is this project's starting
# values (the paper trains no PPO); n_timesteps are provisional budgets, not yet measured
# to plateau on 2 cores.

N30-M5:
  policy: MlpPolicy
  n_timesteps: 450000         # 100 rollouts of one episode x 30 robots
  n_envs: 1
  n_steps: 150
  batch_size: 1125            # 4 minibatches per rollout
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]))"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0                 # the project's reward (see lia_maddpg.yml)

N60-M10:
  policy: MlpPolicy
  n_timesteps: 900000         # 100 rollouts of one episode x 60 robots
  n_envs: 1
  n_steps: 150
  batch_size: 2250
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]))"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0                 # the project's reward (see lia_maddpg.yml)
