# Table II with LIA alone: LIA_MADDPG and MADDPG given the same critic inputs besides LIA.
# The session's MADDPG (sweeps/session.yml) reads the chosen task's features but not the count of
# closer competitors that LIA_MADDPG's critic also reads, so lia_maddpg - maddpg measures LIA
# plus that feature. Here each LIA_MADDPG entry gets its twin:
#   lia_maddpg_paper - maddpg_paper: neither extra input (zoo_configs/lia_maddpg_paper.yml, the
#     paper's sections 3-4; maddpg_paper is that entry with critic_input: joint);
#   lia_maddpg - maddpg_extra: both (maddpg_extra is zoo_configs/maddpg.yml with
#     critic_competition: true; lia_maddpg's runs are sweeps/session.yml's).
# What fits the 2-core session, decided before it ran: N30-M5, three training seeds, the
# budgets of zoo_configs/lia_maddpg.yml; N60-M10 and N90-M10 are left for a later session. Layout
# v1 observations, as every other run of the session. wall_clock_cap_s is a safety net: a run
# that reaches it is left unfinished and resumed by the same command.
#
#   sb3-swarm sweep --spec sweeps/session_twins.yml --runs-dir runs/session --workers 1
#   sb3-swarm report runs/session --out benchmarks/paper/session --copy-data
name: session
seeds: [0, 1, 2]
scales: [N30-M5]
heuristics: [random, greedy, greedy_utility, local_auction, cbaa, oracle]
train: {eval_freq: 50000, eval_episodes: 5, save_freq: 100000}
eval: {scenarios: 100, first_seed: 100000}
algorithms:
  lia_maddpg_paper:
    algo: lia_maddpg
    conf: zoo_configs/lia_maddpg_paper.yml
    budget: {N30-M5: 90000}
    wall_clock_cap_s: 7200
    env_kwargs: {obs_layout: v1}
  maddpg_paper:
    algo: lia_maddpg
    conf: zoo_configs/lia_maddpg_paper.yml
    budget: {N30-M5: 90000}
    wall_clock_cap_s: 7200
    hyperparams: {critic_input: joint}
    env_kwargs: {obs_layout: v1}
  maddpg_extra:
    algo: lia_maddpg
    conf: zoo_configs/maddpg.yml
    budget: {N30-M5: 90000}
    wall_clock_cap_s: 7200
    hyperparams: {critic_competition: true}
    env_kwargs: {obs_layout: v1}
