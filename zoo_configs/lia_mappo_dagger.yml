# LIA_MAPPO that coordinates: the imitation policy's recipe (policies/seeds/lia_mappo-imitation-N60-M10.md;
# the shipped policies/lia_mappo-N60-M10.zip carries its actor after evolution strategies: its card).
#
# Departures from zoo_configs/lia_mappo.yml (the RL-only LIA_MAPPO of the paper comparison),
# each measured on validation scenarios (seeds 90000+; benchmarks/RESULTS.md "Learned
# coordination"):
# - actor_arch: set. The per-task actor also reads a permutation-invariant summary of its
#   neighbours expressed relative to each task (their distance to it against mine, whether
#   they last chose it, whether they sit on it). Observation layout v2 (each task's room).
# - imitation: before RL, DAgger (sb3_swarm.imitation.dagger) from the centralized oracle:
#   round 0 driven by the oracle, rounds 1-3 by the student, every free robot's state labelled
#   with the oracle's choice; the student acts on its own observation only (decentralized
#   execution). Episodes at N60-M10 and at three other scales that are not evaluation presets
#   (N45-M6, N150-M10, N240-M8): training at N60-M10 alone collapsed where capacity differs
#   (N300-M10 0.48-0.73 of the bound against local_auction's 0.77).
# - RL fine-tuning after imitation: value function alone for actor_learning_starts, then PPO
#   with a 5x smaller learning rate and no entropy bonus (an entropy bonus flattens the
#   imitation policy's choices); best_model.zip by validation NATU, which includes the
#   imitation policy itself (validated before RL).
# Units as in SB3: n_timesteps counts robot transitions (RL only; imitation is counted in
# episodes); batch_size counts transitions.

N60-M10:
  policy: MlpPolicy
  n_timesteps: 180000         # 20 rollouts of one 150-step episode x 60 robots, after imitation
  n_envs: 1
  n_steps: 150
  batch_size: 2250
  n_epochs: 5
  learning_rate: 1.0e-4       # 5x below lia_mappo.yml: fine-tuning, not learning from scratch
  gamma: 1.0
  gae_lambda: 0.95
  clip_range: 0.2
  clip_range_vf: 0.2
  ent_coef: 0.0
  value_normalization: true
  actor_learning_starts: 45000  # 5 rollouts of value-only training first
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
