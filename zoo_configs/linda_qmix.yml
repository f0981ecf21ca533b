# LINDA_QMIX: QMIX whose robots build LINDA awareness vectors (Cao et al. 2021) of their
# alpha nearest neighbours, a baseline of the paper's Table I, rl-zoo style
# (sb3-swarm train --algo linda_qmix --env ...). Every QMIX value is qmix.yml's, so that the
# two differ only by the awareness.
#
# Units as in SB3 (DESIGN §4): n_timesteps, learning_starts, buffer_size and
# target_update_interval count timesteps = robot transitions (one swarm step of one copy is
# N of them); batch_size counts sampled swarm steps (each brings N transitions); n_envs is
# the number of swarm copies.
#
# Which values are whose: learning_rate 5e-4, batch_size 32, exploration_final_eps 0.05,
# max_grad_norm 10 and the mixer widths (mixing_embed 32, hypernet_embed 64) are QMIX's
# defaults (pymarl); the 2 x 128 agent network is the paper's. Soft target updates
# (tau 0.01 every swarm step) instead of QMIX's hard copies, n_steps, gamma and the
# exploration decay are this project's choices, taken over from LIA_MADDPG's tuning
# (lia_maddpg.yml: n-step returns carry the binding reward back faster), not tuned for QMIX.
# reward_mode utility and phi3 0 as in lia_maddpg.yml: the congestion term dominated the task
# reward and taught robots to avoid every popular task; with phi3 = 0 the reward is exactly
# phi1 x utility.
# n_timesteps: FPS_NOTE

# LINDA's own values (policy_kwargs): awareness_dim 4 and kl_coefficient 1e-3 are in LINDA's
# ranges (awareness 3-8 per teammate, KL weight 1e-4-1e-3), not tuned here.

N30-M5:
  policy: MlpPolicy
  n_timesteps: 90000          # BUDGET30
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
  policy_kwargs: "dict(hidden=128, n_hidden=2, mixing_embed=32, hypernet_embed=64, awareness_dim=4, kl_coefficient=1e-3)"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0

N60-M10:
  policy: MlpPolicy
  n_timesteps: 120000         # BUDGET60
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
  policy_kwargs: "dict(hidden=128, n_hidden=2, mixing_embed=32, hypernet_embed=64, awareness_dim=4, kl_coefficient=1e-3)"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
