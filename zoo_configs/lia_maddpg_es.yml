# LIA_MADDPG fine-tuned on the swarm's return: the recipe of policies/lia_maddpg-N60-M10.zip
# (issue 21).
#
# Departures from zoo_configs/lia_maddpg_dagger.yml (the recipe of the imitation student),
# measured on held-out scenarios (benchmarks/RESULTS.md "Session 17: evolution strategies"):
# - the same imitation (DAgger from the centralized oracle, 4 rounds of 16 episodes at N60-M10,
#   N45-M6, N150-M10, N240-M8), then evolution: evolution strategies on the swarm's return
#   (sb3_swarm.imitation.evolution) instead of the critic's per-robot actor update. Each
#   iteration perturbs the actor's output layer, layer norms and biases (subspace: affine, 449
#   parameters) along 16 random directions, both signs, drives 8 training scenarios at N30-M5
#   and 8 at N60-M10 with every robot running each perturbed actor (argmax choices), and moves
#   the parameters by Adam along the directions whose swarms earned more (centred ranks). The
#   reward is the utility the evaluation measures, summed over the swarm, over the scenario's
#   bound; no teacher after imitation. The actor kept is the best of the validations every 5
#   iterations (30 validation scenarios per scale, seeds 90000+, the imitation policy included).
#   Why: every per-robot credit tried (LIA critic, difference reward, exact one-robot
#   rollouts) lowered the student, because all robots share the change (RESULTS, session 10).
# - RL with the critic: none. n_timesteps only fills the warm-up (learning_starts); the zip is
#   the evolved policy in LIA_MADDPG's frame.
# Measured from scratch at seeds 0, 1, 2 with these 40 iterations (RESULTS "Session 19"): held-out
# gain over each seed's own imitation policy +0.006 / +0.011 / +0.006 / +0.006 NATU on average from
# N30-M5 to N300-M10 (seed 2 kept its start); the run writes imitation_model.zip beside its model,
# logs each iteration (evolution/* in tensorboard) and resumes an interrupted evolution.
# Units as in SB3 (docs/design.md §4): n_timesteps, learning_starts, buffer_size count robot
# transitions; batch_size counts sampled swarm steps.

N60-M10:
  policy: MlpPolicy
  n_timesteps: 600            # 10 swarm steps x 60 robots: the warm-up only, no RL update
  n_envs: 1
  learning_rate: 1.0e-3       # critic, as the paper
  actor_learning_rate: 2.0e-4
  tau: 0.01                   # paper: eta = 0.01
  batch_size: 32
  gamma: 1.0
  n_steps: 25
  learning_starts: 600        # = n_timesteps: no gradient step
  buffer_size: 200000
  train_freq: 1
  gradient_steps: 1
  exploration_sigma: 0.1
  exploration_epsilon: 0.02
  actor_update: expected
  gumbel_temperature: 0.3
  policy_kwargs: "dict(net_arch=[128, 128], actor_arch='set')"
  imitation:
    teacher: oracle
    scales: [N60-M10, N45-M6, N150-M10, N240-M8]
    rounds: 4
    episodes: 16
    epochs: 2
  evolution:
    scales: [N30-M5, N60-M10]
    validation_scales: [N30-M5, N60-M10]
    validation_scenarios: 30
    subspace: affine
    iterations: 40
    pairs: 16
    scenarios: 8
    sigma: 0.03
    learning_rate: 0.005
    validate_every: 5
    workers: 2              # the result does not depend on it
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
