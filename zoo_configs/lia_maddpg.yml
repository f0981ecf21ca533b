# LIA_MADDPG (paper section 3), rl-zoo style: one entry per swarm env (sb3-swarm train --env ...).
#
# Units as in SB3 (docs/design.md §4): n_timesteps, learning_starts, buffer_size count timesteps =
# robot transitions (one swarm step of one copy is N of them); batch_size counts sampled
# swarm steps (each brings N transitions); n_envs is the number of swarm copies.
#
# Which values are the paper's: learning_rate (critic Adam 1e-3), actor_learning_rate (actor
# Adam 2e-3), tau (soft update eta = 0.01) and the 2 x 128 networks (policy_kwargs) are the
# paper's. gamma, n_steps, phi3, batch_size, exploration_* are this project's tuned values
# (the reasons are under N60-M10). n_timesteps: what fits a 2-core session (N30-M5: about
# 4 minutes alone; N60-M10: about 25 minutes alone), not a measured plateau.

N30-M5:
  policy: MlpPolicy
  n_timesteps: 90000          # 3000 swarm steps x 30 robots
  n_envs: 1                   # swarm copies
  learning_rate: 1.0e-3       # paper: critic Adam 1e-3
  actor_learning_rate: 2.0e-3 # paper: actor Adam 2e-3
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 32              # swarm steps per gradient step (32 x 30 transitions)
  gamma: 1.0                  # the utility is undiscounted (see N60-M10)
  n_steps: 25                 # n-step returns over swarm steps
  learning_starts: 3000       # timesteps: 100 swarm steps of uniform random scores
  buffer_size: 100000         # timesteps
  train_freq: 1
  gradient_steps: 1
  exploration_sigma: 0.1
  exploration_epsilon: 0.02
  actor_update: expected      # tuned: expected Q over a softmax of every task (see N60-M10)
  gumbel_temperature: 0.3
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: utility
    phi3: 0.0

N60-M10:
  # The shipped policy's entry (policies/seeds/lia_maddpg-imitation-N60-M10.md). Tuned on N30-M5 validation
  # scenarios (seeds 90000+): the congestion term phi3 of the reward dominated the task reward
  # (about -1 per excess robot per step against at most 10 per binding) and taught robots to
  # avoid every popular task, so phi3 = 0 (the reward is then exactly phi1 x utility);
  # gamma = 1 because the utility is undiscounted; 25-step returns because one-step TD with
  # eta = 0.01 carried the binding reward back too slowly (0.09 -> 0.30 NATU at equal budget);
  # actor_update = expected (the actor maximises the critic's Q averaged over a softmax of every
  # task) instead of the paper's straight-through Gumbel-softmax: at 120k timesteps it reached
  # held-out NATU 0.553 vs 0.422 for Gumbel at 420k (policies/seeds/lia_maddpg-imitation-N60-M10.md).
  policy: MlpPolicy
  n_timesteps: 420000         # 7000 swarm steps x 60 robots
  n_envs: 1
  learning_rate: 1.0e-3       # paper: critic Adam 1e-3
  actor_learning_rate: 2.0e-3 # paper: actor Adam 2e-3
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 32              # swarm steps (32 x 60 transitions)
  gamma: 1.0
  n_steps: 25
  learning_starts: 6000       # timesteps: 100 swarm steps of uniform random scores
  buffer_size: 420000
  train_freq: 1
  gradient_steps: 1
  exploration_sigma: 0.1
  exploration_epsilon: 0.02
  actor_update: expected      # tuned: expected Q over a softmax of every task (see N60-M10)
  gumbel_temperature: 0.3
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
