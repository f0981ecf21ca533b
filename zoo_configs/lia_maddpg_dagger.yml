# LIA_MADDPG that coordinates: the imitation policy's recipe (policies/seeds/lia_maddpg-imitation-N60-M10.md;
# the shipped policies/lia_maddpg-N60-M10.zip is it after zoo_configs/lia_maddpg_es.yml's evolution).
#
# Departures from zoo_configs/lia_maddpg.yml (the RL-only LIA_MADDPG of the paper comparison;
# the paper's own settings are zoo_configs/lia_maddpg_paper.yml), each measured on validation
# scenarios (seeds 90000+; benchmarks/RESULTS.md "Learned coordination"):
# - actor_arch: set. The per-task actor also reads a permutation-invariant summary of its
#   neighbours expressed relative to each task (their distance to it against mine, whether
#   they last chose it, whether they sit on it). Observation layout v2 (each task's room).
# - imitation: before RL, DAgger (sb3_swarm.imitation.dagger) from the centralized oracle:
#   round 0 driven by the oracle, rounds 1-3 by the student, every free robot's state labelled
#   with the oracle's choice; the student acts on its own observation only (decentralized
#   execution). Episodes at N60-M10 and at three other scales that are not evaluation presets
#   (N45-M6, N150-M10, N240-M8): training at N60-M10 alone collapsed where capacity differs.
# - RL fine-tuning after imitation: the LIA critic alone until actor_learning_starts (updates
#   through an untrained critic undo the imitation policy), then the expected-Q actor update
#   with a 10x smaller actor learning rate; learning_starts of 10 swarm steps (uniform random
#   scores would fill the replay with choices the policy never makes); best_model.zip by
#   validation NATU, which includes the imitation policy itself (validated before RL).
# Units as in SB3 (docs/design.md §4): n_timesteps, learning_starts, buffer_size count robot
# transitions; batch_size counts sampled swarm steps.

N30-M5:
  # The main job's recipe (sb3-swarm quickstart embeds it; a test keeps the two equal): a short
  # DAgger imitation of the oracle at three scales, then RL fine-tuning with the two departures
  # that let RL keep and lift what imitation gave (benchmarks/RESULTS.md "RL fine-tuning"):
  # reward_mode difference (a paid binding is charged what the robot it displaces would have been
  # paid) and teacher_kl (KL to the imitation policy in the actor loss, kickstarting).
  policy: MlpPolicy
  n_timesteps: 30000          # 1000 swarm steps x 30 robots of RL, after imitation
  n_envs: 1
  learning_rate: 1.0e-3       # critic, as the paper
  actor_learning_rate: 2.0e-4 # 10x below the paper's 2e-3: fine-tuning
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 32
  gamma: 1.0
  n_steps: 25
  learning_starts: 300        # 10 swarm steps
  actor_learning_starts: 9000 # 300 swarm steps of critic-only training first
  teacher_kl: 1.0             # KL(imitation policy || actor), kickstarting
  buffer_size: 100000
  train_freq: 1
  gradient_steps: 1
  exploration_sigma: 0.1
  exploration_epsilon: 0.02
  actor_update: expected
  gumbel_temperature: 0.3
  policy_kwargs: "dict(net_arch=[128, 128], actor_arch='set')"
  imitation:
    teacher: oracle
    scales: [N30-M5, N60-M10, N45-M6]
    rounds: 4                 # 3 rounds of 6 episodes: held-out 0.674 with default kernels
    episodes: 8
    epochs: 2
  env_kwargs:
    reward_mode: difference
    phi3: 0.0
    max_tasks: 10             # observations padded to 10 task slots: it imitates at N60-M10 too

N60-M10:
  policy: MlpPolicy
  n_timesteps: 120000         # 2000 swarm steps x 60 robots, after imitation
  n_envs: 1
  learning_rate: 1.0e-3       # critic, as the paper
  actor_learning_rate: 2.0e-4 # 10x below the paper's 2e-3: fine-tuning
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 32
  gamma: 1.0
  n_steps: 25
  learning_starts: 600        # 10 swarm steps
  actor_learning_starts: 60000  # 1000 swarm steps of critic-only training first
  buffer_size: 200000
  train_freq: 1
  gradient_steps: 1
  exploration_sigma: 0.1
  exploration_epsilon: 0.02
  actor_update: expected
  gumbel_temperature: 0.3
  policy_kwargs: "dict(net_arch=[128, 128], actor_arch='set')"
  imitation:
    teacher: oracle
    scales: [N60-M10, N45-M6, N150-M10, N240-M8]
    rounds: 4
    episodes: 16
    epochs: 2
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
