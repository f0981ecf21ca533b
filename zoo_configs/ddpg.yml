# Ind_DDPG: SB3's DDPG as parameter-shared independent learners on per-task scores
# (continuous actions, argmax over valid tasks), the paper's Ind_DDPG baseline, with the per-task
# encoder every MARL method of this project has (sb3_swarm/common/features_extractor.py): the
# actor is a linear map (then tanh) of the per-task scores, the critic 2 x 128 on its own
# encoder's scores and the action. The flat-MLP version is zoo_configs/ddpg_mlp.yml (ddpg_mlp).
#
# Units as in SB3: n_timesteps, learning_starts, buffer_size count timesteps = robot
# transitions; one VecEnv step is N of them. n_envs is the number of swarm copies.
# Paper's values: Adam 1e-3 (critic; SB3's DDPG has one learning rate), soft update tau = 0.01.
# Everything but policy_kwargs is ddpg_mlp.yml's. Measured (N30-M5, seed 0, 10 validation
# scenarios from seed 90000, 2 busy cores): it does not learn either: validation NATU between
# -1.26 and -0.82 over 300k timesteps; with per-slot embeddings flattened and an actor head of
# 64, -0.816 from 100k on: one task slot for every robot, as PPO. (ddpg_mlp, for comparison:
# held-out NATU -0.77 over its three seeds.) The budgets are ddpg_mlp.yml's: there is no
# plateau to tune them to.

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
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('sb3_swarm.common.features_extractor').PerTaskExtractor, net_arch=dict(pi=[], qf=[128, 128]))"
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
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('sb3_swarm.common.features_extractor').PerTaskExtractor, net_arch=dict(pi=[], qf=[128, 128]))"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0                 # the project's reward (see lia_maddpg.yml)
