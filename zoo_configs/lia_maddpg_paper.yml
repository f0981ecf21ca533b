# LIA_MADDPG as the paper's sections 3 and 4 describe it, rl-zoo style
# (sb3-swarm train --algo lia_maddpg --env N30-M5 --conf zoo_configs/lia_maddpg_paper.yml).
# The project's tuned entry is zoo_configs/lia_maddpg.yml; this one is for reproducing the paper.
#
# Units as in SB3 (docs/design.md §4): n_timesteps, learning_starts, buffer_size count timesteps =
# robot transitions (one swarm step of one copy is N of them); batch_size counts sampled
# swarm steps (each brings N transitions); n_envs is the number of swarm copies.
#
# The paper's values (section 3: eq. 14-20, Algorithm 1; section 4.1):
# - critic G(o_i, a_i, phi_i(o), phi_i(a)) over the related set (alpha = 10 nearest plus the
#   robots on the same task, eq. 16 weights with beta = -1): critic_input lia, whole
#   observations, and neither of the project's extra critic inputs
#   (critic_task_features, critic_competition: false);
# - the actor update through a straight-through Gumbel-softmax action (discrete MADDPG,
#   actor_update gumbel, temperature 1), 1-step TD targets (eq. 19: n_steps 1);
# - 2 x 128 actor and critic with residual connections and batch normalisation, the actor a
#   fully connected network on o_i (actor_arch mlp);
# - Adam 1e-3 (critic) and 2e-3 (actor), soft update eta = 0.01, batch of 64 (here 64 swarm
#   steps: with one gradient step per env step this is the paper's N updates of 64 samples,
#   docs/design.md §4), a replay buffer of 5000 joint samples (5000 swarm steps: 150000 timesteps at
#   N30-M5, 300000 at N60-M10), prioritised replay (Schaul et al.'s alpha 0.6, beta 0.4; the
#   paper gives no exponents);
# - reward_mode paper with phi1 = 10, phi2 = 0.001, phi3 = 1 (the defaults; eq. 8 clipped at 0
#   as docs/design.md §2 decides).
# The paper gives no discount factor: gamma 0.95 is MADDPG's (Lowe et al. 2017). Not the
# paper's either (it is silent): the exploration noise (Gaussian, std 0.1, no uniform draws),
# 100 swarm steps of uniform scores before learning, gradient clipping at 10 and no logit
# penalty. n_timesteps: zoo_configs/lia_maddpg.yml's budgets, so that the two compare at equal
# experience.

N30-M5:
  policy: MlpPolicy
  n_timesteps: 90000          # 3000 swarm steps x 30 robots
  n_envs: 1
  critic_input: lia
  critic_task_features: false
  critic_competition: false
  learning_rate: 1.0e-3       # paper: critic Adam 1e-3
  actor_learning_rate: 2.0e-3 # paper: actor Adam 2e-3
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 64              # paper: 64
  gamma: 0.95                 # MADDPG's (the paper gives none)
  n_steps: 1                  # paper: 1-step TD (eq. 19)
  buffer_size: 150000         # paper: 5000 joint samples x 30 robots
  prioritized_replay: true    # paper: prioritised experience replay
  priority_alpha: 0.6
  priority_beta: 0.4
  learning_starts: 3000       # 100 swarm steps of uniform random scores
  train_freq: 1
  gradient_steps: 1
  actor_update: gumbel        # paper: straight-through Gumbel-softmax (discrete MADDPG)
  gumbel_temperature: 1.0
  exploration_sigma: 0.1
  exploration_epsilon: 0.0
  logit_regularization: 0.0
  policy_kwargs: "dict(net_arch=[128, 128], normalization='batch', actor_arch='mlp')"
  env_kwargs:
    reward_mode: paper        # paper: eq. 7-9 (phi1 = 10, phi2 = 0.001, phi3 = 1)

N60-M10:
  policy: MlpPolicy
  n_timesteps: 420000         # 7000 swarm steps x 60 robots
  n_envs: 1
  critic_input: lia
  critic_task_features: false
  critic_competition: false
  learning_rate: 1.0e-3       # paper
  actor_learning_rate: 2.0e-3 # paper
  tau: 0.01                   # paper
  batch_size: 64              # paper
  gamma: 0.95                 # MADDPG's
  n_steps: 1                  # paper
  buffer_size: 300000         # paper: 5000 joint samples x 60 robots
  prioritized_replay: true    # paper
  priority_alpha: 0.6
  priority_beta: 0.4
  learning_starts: 6000       # 100 swarm steps of uniform random scores
  train_freq: 1
  gradient_steps: 1
  actor_update: gumbel        # paper
  gumbel_temperature: 1.0
  exploration_sigma: 0.1
  exploration_epsilon: 0.0
  logit_regularization: 0.0
  policy_kwargs: "dict(net_arch=[128, 128], normalization='batch', actor_arch='mlp')"
  env_kwargs:
    reward_mode: paper        # paper
