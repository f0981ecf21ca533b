# IPPO: SB3's PPO as parameter-shared independent learners (discrete actions = task index), with
# the per-task encoder every MARL method of this project has (sb3_swarm/common/features_extractor.py:
# one shared network scores each task slot; PPO's action head is a linear map of those scores,
# its value head 2 x 64 on them). The flat-MLP version is zoo_configs/ppo_mlp.yml (row ppo_mlp).
#
# Units as in SB3: n_timesteps counts timesteps = robot transitions; n_steps is per sub-env,
# so one rollout is n_steps x N x n_envs transitions (n_steps: 150 = one full episode);
# batch_size counts transitions. n_envs is the number of swarm copies.
# Everything but policy_kwargs is ppo_mlp.yml's (this project's starting values; the paper trains
# no PPO). Measured (N30-M5, seed 0, 10 validation scenarios from seed 90000, 2 busy cores): it
# still collapses to one task slot for every robot, as the flat MLP does: validation NATU -0.816
# at every evaluation up to 900k timesteps (per-slot embeddings flattened, policy head 64: -0.730;
# gamma 1.0 and learning rate 5e-4: -0.730 up to 360k). Its stochastic per-step choices make
# robots dither between tasks, and the linear head learns the one consistent choice it can
# express at once: the same slot for everyone (MAPPO's actor, whose logits are the per-task scores
# themselves, does not). The budgets are ppo_mlp.yml's: there is no plateau to tune them to.
# Also tried in session 5 (N30-M5, seed 0, 450k timesteps, 10 validation scenarios, best of the
# evaluations every 90k; load 3-4): a separate extractor for the value function
# (share_features_extractor=False) -0.671, the same with ortho_init=False -0.793, rewards
# normalized by VecNormalize (norm_reward) -0.795, and that with ent_coef 0 -0.816: the collapse
# is not the shared extractor, the value scale or the entropy bonus.

N30-M5:
  policy: MlpPolicy
  n_timesteps: 450000         # 100 rollouts of one episode x 30 robots
  n_envs: 1
  n_steps: 150
  batch_size: 1125            # 4 minibatches per rollout
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('sb3_swarm.common.features_extractor').PerTaskExtractor, net_arch=dict(pi=[], vf=[64, 64]))"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0                 # the project's reward (see lia_maddpg.yml)

N60-M10:
  policy: MlpPolicy
  n_timesteps: 900000         # 100 rollouts of one episode x 60 robots
  n_envs: 1
  n_steps: 150
  batch_size: 2250
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('sb3_swarm.common.features_extractor').PerTaskExtractor, net_arch=dict(pi=[], vf=[64, 64]))"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0                 # the project's reward (see lia_maddpg.yml)
