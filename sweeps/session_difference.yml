# Table II with the difference reward (issue 21): LIA_MADDPG against its twin with the same
# other critic inputs (maddpg_extra: the joint critic, the chosen task's features and the
# closer competitors), each trained with the per-robot utility reward (zoo_configs/lia_maddpg.yml,
# zoo_configs/maddpg.yml with critic_competition) and with reward_mode: difference
# (zoo_configs/lia_maddpg_scratch.yml; the twin's yaml with the same reward). Budgets: those of
# sweeps/session_twins.yml (the first Table II), decided before the runs; layout v2 (the
# default now; the first Table II ran on v1), so the utility pair is re-run beside.
#
#   sb3-swarm sweep --spec sweeps/session_difference.yml --runs-dir runs/difference --workers 1
#   sb3-swarm report runs/difference --out benchmarks/paper/difference --copy-data
name: difference
seeds: [0, 1, 2]
scales: [N30-M5]
heuristics: [random, greedy, greedy_utility, local_auction, cbaa, oracle]
train: {eval_freq: 15000, eval_episodes: 20}
eval: {scenarios: 100, first_seed: 100000}
algorithms:
  lia_maddpg:
    algo: lia_maddpg
    conf: zoo_configs/lia_maddpg.yml
    budget: {N30-M5: 90000}
    wall_clock_cap_s: 3600
  maddpg_extra:
    algo: lia_maddpg
    conf: zoo_configs/maddpg.yml
    budget: {N30-M5: 90000}
    wall_clock_cap_s: 3600
    hyperparams: {critic_competition: true}
  lia_maddpg_difference:
    algo: lia_maddpg
    conf: zoo_configs/lia_maddpg_scratch.yml
    budget: {N30-M5: 90000}
    wall_clock_cap_s: 3600
  maddpg_extra_difference:
    algo: lia_maddpg
    conf: zoo_configs/maddpg.yml
    budget: {N30-M5: 90000}
    wall_clock_cap_s: 3600
    hyperparams: {critic_competition: true}
    env_kwargs: {reward_mode: difference}
