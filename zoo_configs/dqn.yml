# Ind_DQN: SB3's DQN as parameter-shared independent learners (every robot is one sub-env of
# the swarm VecEnv, discrete actions = task index), the paper's Ind_DQN baseline, with the
# per-task encoder every MARL method of this project has (sb3_swarm/common/features_extractor.py:
# one shared network scores each task slot on that slot's features; DQN's head is a linear map
# of those scores to the Q-values). The flat-MLP version is zoo_configs/dqn_mlp.yml (dqn_mlp).
#
# Units as in SB3: n_timesteps, learning_starts, buffer_size, target_update_interval count
# timesteps = robot transitions; one VecEnv step is N of them (train_freq: 1 trains once per
# swarm step). n_envs is the number of swarm copies.
# Paper's values: Adam 1e-3. Everything but policy_kwargs is dqn_mlp.yml's (this project's
# starting values). Measured (N30-M5, seed 0, 10 validation scenarios from seed 90000, 2 busy
# cores), validation NATU every 100k timesteps of this entry: -0.50, 0.07, 0.38, 0.42, 0.55, 0.59
# (dqn_mlp's at 600k: -0.20); per-slot embeddings flattened with a 64 head instead: 0.55 at 600k.
# With a 1.5M budget (epsilon decayed over 450k instead of 180k), every 150k: -0.01, 0.18, 0.40,
# 0.52, 0.51, 0.51, 0.56, 0.60, 0.55, 0.58: a plateau from about 600k. So the budgets stay
# dqn_mlp's, 600k / 900k (20000 / 15000 swarm steps), and the two compare at equal experience.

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
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('sb3_swarm.common.features_extractor').PerTaskExtractor, net_arch=[])"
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
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('sb3_swarm.common.features_extractor').PerTaskExtractor, net_arch=[])"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0                 # the project's reward (see lia_maddpg.yml)
