# The paper's third training scale (N = 90) for the three LIA / no-LIA pairs of Table II, with
# what was left of the second 2-core session after sweeps/session.yml: one training seed,
# decided before it ran. Budgets as sweeps/paper.yml decides them for N90-M10 (the N60-M10 yaml
# entry through conf_entry, for the same number of swarm steps: 1.5 x the session's N60-M10
# budget). Same held-out suite (100 scenarios from seed 100000).
# Budgets are timesteps; wall_clock_cap_s is a safety net: a run that reaches it is checkpointed
# and left unfinished (never reported), and the same command resumes it. The first pass ran
# with caps of 1200 s (LIA_MADDPG / MADDPG) and 600 s (the others), which stopped LIA_MADDPG,
# MAAC and LIA_MAAC short of their budgets; those three were re-run to budget with these caps.
# They are pinned to observation layout v1 (env_kwargs), the layout every other run of the
# session was trained with (layout v2 came later), so that each pair differs only by LIA.
#
#   sb3-swarm sweep --spec sweeps/session_n90.yml --runs-dir runs/session --workers 2
#   sb3-swarm report runs/session --out benchmarks/paper/session --copy-data
name: session
seeds: [0]
scales: [N90-M10]
heuristics: [random, greedy, greedy_utility, local_auction, cbaa, oracle]
train: {eval_freq: 50000, eval_episodes: 5, save_freq: 100000}
eval: {scenarios: 100, first_seed: 100000}
algorithms:
  lia_maddpg:
    conf: zoo_configs/lia_maddpg.yml
    conf_entry: N60-M10
    budget: {N90-M10: 270000}
    wall_clock_cap_s: 7200
    env_kwargs: {obs_layout: v1}
  maddpg:
    conf: zoo_configs/maddpg.yml
    conf_entry: N60-M10
    budget: {N90-M10: 270000}
    wall_clock_cap_s: 7200
  maac:
    conf: zoo_configs/maac.yml
    conf_entry: N60-M10
    budget: {N90-M10: 288000}
    wall_clock_cap_s: 7200
    env_kwargs: {obs_layout: v1}
  lia_maac:
    conf: zoo_configs/lia_maac.yml
    conf_entry: N60-M10
    budget: {N90-M10: 288000}
    wall_clock_cap_s: 7200
    env_kwargs: {obs_layout: v1}
  mappo:
    conf: zoo_configs/mappo.yml
    conf_entry: N60-M10
    budget: {N90-M10: 2250000}
    wall_clock_cap_s: 7200
  lia_mappo:
    conf: zoo_configs/lia_mappo.yml
    conf_entry: N60-M10
    budget: {N90-M10: 2250000}
    wall_clock_cap_s: 7200
