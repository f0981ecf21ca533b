# Ind_DDPG on a flat MLP, the labelled row ddpg_mlp (sb3-swarm train --algo ddpg): SB3's DDPG
# exactly as zoo_configs/ddpg.yml was before it took the per-task encoder
# (sb3_swarm/common/features_extractor.py), so that Table I shows what the encoder changes.
#
# Ind_DDPG: SB3's DDPG as parameter-shared independent learners on per-task scores
# (continuous actions, argmax over valid tasks), the paper's Ind_DDPG baseline.
#
# Units as in SB3: n_timesteps, learning_starts, buffer_size count timesteps = robot
# transitions; one VecEnv step is N of them. n_envs is the number of swarm copies.
# Paper's values: 2 x 128 networks, Adam 1e-3 (critic; SB3's DDPG has one learning rate),
# soft update tau = 0.01. The rest are this project's starting values; n_timesteps are
# provisional budgets, not yet measured to plateau on 2 cores.

N30-M5:
  policy: MlpPolicy
  n_timesteps: 150000
  n_envs: 1
  learning_rate: 1.0e-3       # paper: Adam 1e-3
  tau: 0.01                   # paper: eta = 0.01
  buffer_size: 100000
  learning_starts: 4500
  batch_size: 256             # transitions
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: utility
    phi3: 0.0                 # the project's reward (see lia_maddpg.yml)

N60-M10:
  policy: MlpPolicy
  n_timesteps: 300000
  n_envs: 1
  learning_rate: 1.0e-3       # paper
  tau: 0.01                   # paper
  buffer_size: 200000
  learning_starts: 9000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: utility
    phi3: 0.0                 # the project's reward (see lia_maddpg.yml)
