# Ind_DQN on a flat MLP, the labelled row dqn_mlp (sb3-swarm train --algo dqn): SB3's DQN
# exactly as zoo_configs/dqn.yml was before it took the per-task encoder
# (sb3_swarm/common/features_extractor.py), so that Table I shows what the encoder changes.
#
# Ind_DQN: SB3's DQN as parameter-shared independent learners (every robot is one sub-env of
# the swarm VecEnv, discrete actions = task index), the paper's Ind_DQN baseline.
#
# Units as in SB3: n_timesteps, learning_starts, buffer_size, target_update_interval count
# timesteps = robot transitions; one VecEnv step is N of them (train_freq: 1 trains once per
# swarm step). n_envs is the number of swarm copies.
# Paper's values: 2 x 128 network and Adam 1e-3. The rest are this project's starting
# values. n_timesteps: at 150k (62 s on one core at N30-M5) validation NATU was still rising
# (-1.15 -> -0.69), so the budgets are 4x / 3x that (about 4 minutes each on one core).

N30-M5:
  policy: MlpPolicy
  n_timesteps: 600000
  n_envs: 1
  learning_rate: 1.0e-3       # paper: Adam 1e-3
  buffer_size: 100000
  learning_starts: 4500
  batch_size: 256             # transitions
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  target_update_interval: 3000
  exploration_fraction: 0.3
  exploration_final_eps: 0.02
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: utility
    phi3: 0.0                 # the project's reward (see lia_maddpg.yml)

N60-M10:
  policy: MlpPolicy
  n_timesteps: 900000
  n_envs: 1
  learning_rate: 1.0e-3       # paper
  buffer_size: 200000
  learning_starts: 9000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  target_update_interval: 6000
  exploration_fraction: 0.3
  exploration_final_eps: 0.02
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: utility
    phi3: 0.0                 # the project's reward (see lia_maddpg.yml)
