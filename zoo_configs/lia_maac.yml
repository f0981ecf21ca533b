# LIA_MAAC: MAAC whose critic attends only to the LIA related set G_i (alpha nearest
# plus same-task robots) with the eq. 16 weights as a log-prior (sb3_swarm/maac).
#
# Units as in SB3 (docs/design.md §4): n_timesteps, learning_starts, buffer_size count timesteps =
# robot transitions (one swarm step of one copy is N of them); batch_size counts sampled
# swarm steps (each brings N transitions); n_envs is the number of swarm copies.
#
# Which values are whose: the 2 x 128 critic (policy_kwargs), learning_rate (critic Adam 1e-3),
# actor_learning_rate (actor Adam 2e-3) and tau (soft update eta = 0.01) are the paper's;
# attention_heads 4 and the soft actor (ent_coef: an entropy temperature, MAAC's reward scale
# 100 with alpha 1 is ent_coef 0.01) are MAAC's (Iqbal & Sha 2019). Taken over from LIA_MADDPG's
# tuning (zoo_configs/lia_maddpg.yml): gamma 1.0 (the utility is undiscounted), 25-step returns,
# reward_mode utility and phi3 = 0. Not tuned, this project's starting values: ent_coef 0.05
# (the utility reward is scaled by phi1 = 10), batch_size 16 at N60-M10 (about 1000 transitions
# per gradient step, as 32 x 30 at N30-M5, so that the budget holds twice the gradient steps).
#
# n_timesteps: a training-time budget, not a plateau: about 5 minutes at N30-M5 and 8 minutes
# at N60-M10 on one core, from fps measured with one torch thread as training timesteps per
# CPU-second of the process (the 2-core machine was shared; evaluation callbacks not counted):
# N30-M5 353 timesteps/s (105000: about 4.8 min), N60-M10 399 timesteps/s (192000: about
# 7.8 min).

N30-M5:
  policy: MlpPolicy
  n_timesteps: 105000        # 3500 swarm steps x 30 robots
  n_envs: 1
  learning_rate: 1.0e-3       # paper: critic Adam 1e-3
  actor_learning_rate: 2.0e-3 # paper: actor Adam 2e-3
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 32              # swarm steps (32 x 30 transitions)
  gamma: 1.0                  # the utility is undiscounted
  n_steps: 25                 # n-step returns over swarm steps
  ent_coef: 0.05              # not tuned (MAAC: 0.01)
  learning_starts: 3000       # 100 swarm steps of uniform valid tasks
  buffer_size: 100000
  train_freq: 1
  gradient_steps: 1
  attention_heads: 4          # MAAC
  lia_alpha: 10               # paper: alpha = 10 nearest robots in G_i
  lia_beta: -1.0              # eq. 16 exponent
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: utility
    phi3: 0.0

N60-M10:
  policy: MlpPolicy
  n_timesteps: 192000        # 3200 swarm steps x 60 robots
  n_envs: 1
  learning_rate: 1.0e-3       # paper: critic Adam 1e-3
  actor_learning_rate: 2.0e-3 # paper: actor Adam 2e-3
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 16              # swarm steps (16 x 60 transitions)
  gamma: 1.0                  # the utility is undiscounted
  n_steps: 25                 # n-step returns over swarm steps
  ent_coef: 0.05              # not tuned (MAAC: 0.01)
  learning_starts: 6000       # 100 swarm steps of uniform valid tasks
  buffer_size: 420000
  train_freq: 1
  gradient_steps: 1
  attention_heads: 4          # MAAC
  lia_alpha: 10               # paper: alpha = 10 nearest robots in G_i
  lia_beta: -1.0              # eq. 16 exponent
  policy_kwargs: "dict(net_arch=[128, 128])"   # paper: 2 x 128
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
