# MADDPG baseline: LIA_MADDPG with critic_input: joint (the critic sees every robot's
# observation and action, concatenated: only for a fixed N, cost grows with N^2).
#
# Units as in SB3 (docs/design.md §4): n_timesteps, learning_starts, buffer_size count timesteps =
# robot transitions (one swarm step of one copy is N of them); batch_size counts sampled
# swarm steps (each brings N transitions); n_envs is the number of swarm copies.
#
# Which values are the paper's: learning_rate (critic Adam 1e-3), actor_learning_rate (actor
# Adam 2e-3), tau (soft update eta = 0.01) and the 2 x 128 networks (policy_kwargs) are the
# paper's. Everything else is LIA_MADDPG's tuned entry (zoo_configs/lia_maddpg.yml: gamma 1,
# 25-step returns, phi3 = 0, the expected-Q actor update), so that the two differ only in the
# critic's input (Table II's LIA vs no-LIA).

N30-M5:
  policy: MlpPolicy
  critic_input: joint         # plain MADDPG: the joint critic
  n_timesteps: 90000          # 3000 swarm steps x 30 robots
  n_envs: 1                   # swarm copies
  learning_rate: 1.0e-3       # paper: critic Adam 1e-3
  actor_learning_rate: 2.0e-3 # paper: actor Adam 2e-3
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 32              # swarm steps per gradient step (32 x 30 transitions)
  gamma: 1.0
  n_steps: 25                 # n-step returns over swarm steps
  learning_starts: 3000       # timesteps: 100 swarm steps of uniform random scores
  buffer_size: 100000         # timesteps
  train_freq: 1
  gradient_steps: 1
  exploration_sigma: 0.1
  exploration_epsilon: 0.02
  actor_update: expected
  gumbel_temperature: 0.3
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: utility
    phi3: 0.0

N60-M10:
  policy: MlpPolicy
  critic_input: joint         # plain MADDPG: the joint critic
  n_timesteps: 300000         # 5000 swarm steps x 60 robots
  n_envs: 1
  learning_rate: 1.0e-3       # paper
  actor_learning_rate: 2.0e-3 # paper
  tau: 0.01                   # paper
  batch_size: 32
  gamma: 1.0
  n_steps: 25
  learning_starts: 6000       # timesteps: 100 swarm steps of uniform random scores
  buffer_size: 300000
  train_freq: 1
  gradient_steps: 1
  exploration_sigma: 0.1
  exploration_epsilon: 0.02
  actor_update: expected
  gumbel_temperature: 0.3
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
