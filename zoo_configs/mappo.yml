# MAPPO: PPO with a shared masked actor on o_i and a centralised value function on
# pooled global state: mean and max of all robots' observations of the swarm copy
# (sb3_swarm/mappo). Discrete actions = task index; padded task slots are masked in the policy.
#
# Units as in SB3: n_timesteps counts timesteps = robot transitions; n_steps is per sub-env,
# so one rollout is n_steps x N x n_envs transitions (n_steps: 150 = one full episode);
# batch_size counts transitions (drawn from free robots' transitions only: bound robots'
# transitions are left out). n_envs is the number of swarm copies.
# MAPPO practices (Yu et al. 2022) on: value normalisation (value_normalization, PopArt-style),
# advantage normalisation, clipped value loss (clip_range_vf, in normalised units),
# learning rate 5e-4 and few epochs (5) over large minibatches. The value head is 2 x 128
# (the paper's network size); the actor is the project's per-task scorer (shared weights per
# task slot, as LIA_MADDPG's actor), which transfers across M. The reward is the utility
# reward without the congestion term (phi3 = 0: the lead engineer found it hurts learning).
# Other values are this project's starting values (the paper trains no PPO); n_timesteps are
# provisional budgets, the same as IPPO's (zoo_configs/ppo.yml), not yet measured to plateau
# on 2 cores.

N30-M5:
  policy: MlpPolicy
  n_timesteps: 450000         # 100 rollouts of one episode x 30 robots
  n_envs: 1
  n_steps: 150
  batch_size: 1125            # about 4 minibatches per rollout (fewer as robots bind)
  n_epochs: 5
  learning_rate: 5.0e-4
  gamma: 1.0                  # the utility is undiscounted; 1.0 beat 0.99 on N30-M5 validation
  gae_lambda: 0.95
  clip_range: 0.2
  clip_range_vf: 0.2
  ent_coef: 0.01
  value_normalization: true
  policy_kwargs: "dict(hidden=128, n_hidden=2)"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0

N60-M10:
  policy: MlpPolicy
  n_timesteps: 900000         # 100 rollouts of one episode x 60 robots
  n_envs: 1
  n_steps: 150
  batch_size: 2250
  n_epochs: 5
  learning_rate: 5.0e-4
  gamma: 1.0                  # the utility is undiscounted; 1.0 beat 0.99 on N30-M5 validation
  gae_lambda: 0.95
  clip_range: 0.2
  clip_range_vf: 0.2
  ent_coef: 0.01
  value_normalization: true
  policy_kwargs: "dict(hidden=128, n_hidden=2)"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
