# LIA_MADDPG by reinforcement learning alone, no imitation: the recipe of
# policies/seeds/lia_maddpg-scratch-N60-M10.zip (issue 21, "RL alone reaches the heuristics").
#
# One departure from zoo_configs/lia_maddpg.yml (everything else is its entry, the README
# snippet's settings): reward_mode = difference. Each robot is paid what the swarm's utility
# gains from its claim: its task reward when it binds, minus the task reward of the free robot
# heading for the same task that its binding displaces (the one just past the task's remaining
# room, ranked as bindings are), and its travel. With the per-robot utility reward
# (reward_mode = utility) a robot that binds first takes a slot from a robot that travelled for
# it and nothing charges it. Validation and evaluation score NATU (the swarm's utility over
# the bound) whatever the training reward. Measured (benchmarks/RESULTS.md "RL alone at N60-M10"):
# at N60-M10, seed 0, validation NATU 0.641 at 240k timesteps against 0.525 with the utility
# reward. The N60-M10 entry's 1.68M timesteps (about 53 minutes of one core; session 8 ran
# 720k, 23 minutes, and stopped still rising) plateau at validation 0.70-0.71 from 840k; the
# best model, at 1.32M (policies/seeds/lia_maddpg-scratch-N60-M10.zip), scores 0.644 / 0.714
# held-out at N30-M5 / N60-M10 (greedy_utility 0.600 / 0.661, local_auction 0.655 / 0.712).
# The buffer stays 720k transitions (the oldest are overwritten after 720k). At N30-M5 and
# 90k timesteps the two rewards are within seed noise (3 seeds).
# Units as in SB3 (docs/design.md §4): n_timesteps, learning_starts, buffer_size count robot
# transitions; batch_size counts sampled swarm steps.

N30-M5:
  policy: MlpPolicy
  n_timesteps: 360000         # 12000 swarm steps x 30 robots
  n_envs: 1
  learning_rate: 1.0e-3       # paper: critic Adam 1e-3
  actor_learning_rate: 2.0e-3 # paper: actor Adam 2e-3
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 32
  gamma: 1.0
  n_steps: 25
  learning_starts: 3000
  buffer_size: 360000
  train_freq: 1
  gradient_steps: 1
  exploration_sigma: 0.1
  exploration_epsilon: 0.02
  actor_update: expected
  gumbel_temperature: 0.3
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: difference
    phi3: 0.0

N60-M10:
  policy: MlpPolicy
  n_timesteps: 1680000        # 28000 swarm steps x 60 robots
  n_envs: 1
  learning_rate: 1.0e-3       # paper: critic Adam 1e-3
  actor_learning_rate: 2.0e-3 # paper: actor Adam 2e-3
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 32
  gamma: 1.0
  n_steps: 25
  learning_starts: 6000
  buffer_size: 720000
  train_freq: 1
  gradient_steps: 1
  exploration_sigma: 0.1
  exploration_epsilon: 0.02
  actor_update: expected
  gumbel_temperature: 0.3
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: difference
    phi3: 0.0
