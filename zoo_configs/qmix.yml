# QMIX (Rashid et al. 2018), a baseline of the paper's Table I, rl-zoo style: one entry per
# swarm env (sb3-swarm train --algo qmix --env ...).
#
# Units as in SB3 (docs/design.md §4): n_timesteps, learning_starts, buffer_size and
# target_update_interval count timesteps = robot transitions (one swarm step of one copy is
# N of them); batch_size counts sampled swarm steps (each brings N transitions); n_envs is
# the number of swarm copies.
#
# Which values are whose: learning_rate 5e-4, batch_size 32, exploration_final_eps 0.05,
# max_grad_norm 10 and the mixer widths (mixing_embed 32, hypernet_embed 64) are QMIX's
# defaults (pymarl); the 2 x 128 agent network is the paper's. Soft target updates
# (tau 0.01 every swarm step, instead of QMIX's hard copies) and the exploration decay are
# this project's untuned choices. gamma 0.99 with 10-step returns (n-step returns carry the
# binding reward back faster, as in lia_maddpg.yml) was checked once: one 60000-timestep
# N30-M5 QMIX run each (seed 0, 10 validation scenarios from seed 90000) gave 0.32 NATU
# against 0.15 with 5-step returns and -0.43 with LIA_MADDPG's gamma 1 and 25 steps (greedy:
# 0.51, random: -1.79).
# reward_mode utility and phi3 0 as in lia_maddpg.yml: the congestion term dominated the task
# reward and taught robots to avoid every popular task; with phi3 = 0 the reward is exactly
# phi1 x utility.
# n_timesteps: about 5 minutes (N30-M5) and 8 minutes (N60-M10) of one core, from the
# training fps after warm-up measured with --num-threads 1 over 6000-12000 timesteps of each
# entry: 1000 (N30-M5) and 810 (N60-M10) timesteps per CPU-second of the process; on the
# shared 2-core machine (load about 7) the wall-clock fps were 490 and 470, so about twice
# as long there. Budgets that fit, not a measured plateau.

N30-M5:
  policy: MlpPolicy
  n_timesteps: 270000         # 9000 swarm steps x 30 robots
  n_envs: 1                   # swarm copies
  learning_rate: 5.0e-4       # QMIX: 5e-4
  batch_size: 32              # QMIX: 32; swarm steps (32 x 30 transitions)
  gamma: 0.99
  n_steps: 10                 # n-step returns over swarm steps
  learning_starts: 3000       # timesteps: 100 swarm steps of uniform valid tasks
  buffer_size: 100000
  train_freq: 1
  gradient_steps: 1
  tau: 0.01                   # soft target update ...
  target_update_interval: 1   # ... every swarm step (QMIX: hard copy every 200 episodes)
  exploration_fraction: 0.3
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.05 # QMIX: 0.05
  max_grad_norm: 10.0         # QMIX: 10
  policy_kwargs: "dict(net_arch=[128, 128], mixing_embed=32, hypernet_embed=64)"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0

N60-M10:
  policy: MlpPolicy
  n_timesteps: 360000         # 6000 swarm steps x 60 robots
  n_envs: 1
  learning_rate: 5.0e-4       # QMIX
  batch_size: 32              # QMIX; swarm steps (32 x 60 transitions)
  gamma: 0.99
  n_steps: 10
  learning_starts: 6000       # timesteps: 100 swarm steps of uniform valid tasks
  buffer_size: 200000
  train_freq: 1
  gradient_steps: 1
  tau: 0.01
  target_update_interval: 1
  exploration_fraction: 0.3
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.05 # QMIX
  max_grad_norm: 10.0         # QMIX
  policy_kwargs: "dict(net_arch=[128, 128], mixing_embed=32, hypernet_embed=64)"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
