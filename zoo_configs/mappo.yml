# MAPPO: PPO with a shared masked actor on o_i and a centralised value function on
# a pooled global state: mean and max of all robots' observations of the swarm copy (sb3_swarm/mappo).
# Discrete actions = task index; padded task slots are masked inside the policy.
#
# Units as in SB3: n_timesteps counts timesteps = robot transitions; n_steps is per sub-env,
# so one rollout is n_steps x N x n_envs transitions (n_steps: 150 = one full episode);
# batch_size counts transitions (drawn from free robots' transitions only: bound robots'
# transitions are left out). n_envs is the number of swarm copies.
#
# MAPPO practices (Yu et al. 2022) on: value normalisation (value_normalization, PopArt-style),
# advantage normalisation, clipped value loss (clip_range_vf, in normalised units),
# learning rate 5e-4, few epochs (5) over large minibatches. The value head is 2 x 128 (the
# paper's network size); the actor is the project's per-task scorer (shared weights per task
# slot, as LIA_MADDPG's actor; the flat actor_arch='mlp' did not learn: NATU -0.7 at 450k on
# N30-M5). Reward: utility, without the congestion term (phi3 = 0: the lead engineer found it
# hurts learning). gamma = 1.0 because the utility is undiscounted (it beat 0.99 on N30-M5
# validation: 0.56 vs 0.51 NATU at 450k). Other values are this project's starting values.
#
# Budgets measured (seed 0, 20 validation scenarios, seeds 90000-90019, 2 busy CPU cores,
# one torch thread): N30-M5 900k timesteps in about 105 s, validation NATU 0.59 (peak 0.61);
# N60-M10 1.5M in about 3.5 min, NATU 0.66 (plateau from ~1.3M). On the same scenarios: greedy 0.52 / 0.50,
# greedy_utility 0.61 / 0.69, oracle 0.84 / 0.89 (N30-M5 / N60-M10).

N30-M5:
  policy: MlpPolicy
  n_timesteps: 900000         # 200 rollouts of one episode x 30 robots (plateau from ~550k)
  n_envs: 1
  n_steps: 150
  batch_size: 1125            # about 4 minibatches per rollout (fewer as robots bind)
  n_epochs: 5
  learning_rate: 5.0e-4
  gamma: 1.0
  gae_lambda: 0.95
  clip_range: 0.2
  clip_range_vf: 0.2
  ent_coef: 0.01
  value_normalization: true
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0

N60-M10:
  policy: MlpPolicy
  n_timesteps: 1500000        # about 167 rollouts of one episode x 60 robots
  n_envs: 1
  n_steps: 150
  batch_size: 2250
  n_epochs: 5
  learning_rate: 5.0e-4
  gamma: 1.0
  gae_lambda: 0.95
  clip_range: 0.2
  clip_range_vf: 0.2
  ent_coef: 0.01
  value_normalization: true
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
