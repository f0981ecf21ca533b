# LIA_MADDPG whose robots talk: the recipe of policies/lia_maddpg-comm-N60-M10.zip (issue 22).
#
# Departures from zoo_configs/lia_maddpg_dagger.yml (the recipe of the message-free student),
# measured on validation scenarios (seeds 90000+; benchmarks/RESULTS.md "Learned messages"):
# - actor_arch: comm. Each robot's state starts as an embedding of its own observation; then
#   comm_rounds = 2 rounds in which every robot sends message_width = 32 floats to the robots
#   that observe it, and each robot folds what its alpha = 10 nearest sent (with their relative
#   position and velocity) into its state; every task is scored on its features, the set
#   encoder's summary of the neighbours relative to it (as actor_arch 'set') and that state.
#   Without the set encoder the same messages reached validation NATU 0.744 at N60-M10 against
#   the set student's 0.766 (30 scenarios), so it is kept beside them.
#   Decentralized execution: a robot uses its own observation and what its observed neighbours
#   send it in that decision step, nothing pooled over the swarm. Neighbour identities come
#   from the observations (ObservationView.neighbor_rows), so the policy acts on whole swarms.
# - imitation: the same DAgger from the centralized oracle as lia_maddpg_dagger.yml (4 rounds
#   of 16 episodes at N60-M10, N45-M6, N150-M10, N240-M8; 2 epochs a round), on whole swarm
#   steps: the loss is over the free robots, the messages run between all of them.
# - RL: none. n_timesteps only fills the warm-up (learning_starts), no gradient step is taken:
#   RL after imitation did not improve the message-free student (lia_maddpg_dagger.yml's notes)
#   and costs far more with messages; the zip is the imitation policy in LIA_MADDPG's frame.
# Units as in SB3 (docs/design.md §4): n_timesteps, learning_starts, buffer_size count robot
# transitions; batch_size counts sampled swarm steps.

N60-M10:
  policy: MlpPolicy
  n_timesteps: 600            # 10 swarm steps x 60 robots: the warm-up only, no RL update
  n_envs: 1
  learning_rate: 1.0e-3       # critic, as the paper
  actor_learning_rate: 2.0e-4 # 10x below the paper's 2e-3, for a fine-tuning that starts later
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 32
  gamma: 1.0
  n_steps: 25
  learning_starts: 600        # = n_timesteps: no gradient step
  actor_learning_starts: 60000
  buffer_size: 200000
  train_freq: 1
  gradient_steps: 1
  exploration_sigma: 0.1
  exploration_epsilon: 0.02
  actor_update: expected
  gumbel_temperature: 0.3
  policy_kwargs: "dict(net_arch=[128, 128], actor_arch='comm', comm_rounds=2, message_width=32)"
  imitation:
    teacher: oracle
    scales: [N60-M10, N45-M6, N150-M10, N240-M8]
    rounds: 4
    episodes: 16
    epochs: 2
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
