# LIA_MADDPG whose robots talk: the recipe of policies/lia_maddpg-comm-N60-M10.zip (issue 22).
#
# Departures from zoo_configs/lia_maddpg_dagger.yml (the recipe of the message-free student),
# measured on held-out scenarios (benchmarks/RESULTS.md "Session 16: bid lists"):
# - actor_arch: comm, message_scope: bids. The actor scores every task twice with one network
#   (the set actor's: each task's features and a set encoder of the neighbours relative to it).
#   The first scoring reads nothing else; its log-probabilities are the robot's bids. Then, in
#   each of comm_rounds = 5 rounds, every robot sends per task the message_width = 11 highest
#   distinct bids it has heard (its own to start with) to the robots that observe it, and keeps
#   the 11 highest distinct ones among its list and its alpha = 10 nearest robots' lists
#   (sb3_swarm.common.messages.BidConsensus: no weights, exact over the 5-hop neighbourhood).
#   The second scoring reads, beside the set actor's inputs, the robot's margin over the bid
#   that the task's room lets in last, how many outbid it, and the listed bids relative to its
#   own; its argmax is the action. 11 = alpha + 1: the observed room never exceeds alpha.
#   Decentralized execution: a robot uses its own observation and what its observed neighbours
#   send it in that decision step; nothing is pooled over the swarm. Neighbour identities come
#   from the observations (ObservationView.neighbor_rows), so the policy acts on whole swarms.
#   Before (session 7): message_scope robot, 2 rounds of 32 learned floats, 0.690 / 0.752 at
#   N30-M5 / N60-M10 (100 held-out scenarios), under the message-free student.
# - imitation: warm_start from the message-free student (its weights; the columns that read
#   the heard features start at zero, so the actor starts as the student), then 3 DAgger rounds
#   of 24 episodes from the centralized oracle at N60-M10, N45-M6, N150-M10, N240-M8, 2 epochs a
#   round at learning rate 3e-4, on whole swarm steps; both scorings are fitted to the oracle's
#   choices (the first one's log-probabilities are the bids, so they are taught too).
# - RL: none. n_timesteps only fills the warm-up (learning_starts), no gradient step is taken;
#   the zip is the imitation policy in LIA_MADDPG's frame.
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
  policy_kwargs: "dict(net_arch=[128, 128], actor_arch='comm', comm_rounds=5, message_width=11, message_scope='bids')"
  imitation:
    teacher: oracle
    warm_start: policies/seeds/lia_maddpg-imitation-N60-M10.zip
    scales: [N60-M10, N45-M6, N150-M10, N240-M8]
    rounds: 3
    episodes: 24
    epochs: 2
    learning_rate: 3.0e-4
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
