# The paper's third training scale (N = 90) for the three LIA / no-LIA pairs of Table II, with
# what was left of the second 2-core session after sweeps/session.yml: one training seed,
# decided before it ran. Budgets as sweeps/paper.yml decides them for N90-M10 (the N60-M10 yaml
# entry through conf_entry, for the same number of swarm steps: 1.5 x the session's N60-M10
# budget); wall-clock caps as in sweeps/session.yml (1200 s for LIA_MADDPG / MADDPG, 600 s for
# the others, two runs sharing the two cores), so runs that need more are evaluated as they
# stand and marked capped in done.json. Same held-out suite (100 scenarios from seed 100000).
#
#   sb3-swarm sweep --spec sweeps/session_n90.yml --runs-dir runs/session --workers 2
#   sb3-swarm report runs/session --out benchmarks/paper/session --copy-data
name: session
seeds: [0]
scales: [N90-M10]
heuristics: [greedy, greedy_utility, oracle]
train: {eval_freq: 50000, eval_episodes: 5, save_freq: 100000}
eval: {scenarios: 100, first_seed: 100000}
algorithms:
  lia_maddpg:
    conf: zoo_configs/lia_maddpg.yml
    conf_entry: N60-M10
    budget: {N90-M10: 270000}
    wall_clock_cap_s: 1200
  maddpg:
    conf: zoo_configs/maddpg.yml
    conf_entry: N60-M10
    budget: {N90-M10: 270000}
    wall_clock_cap_s: 1200
  maac:
    conf: zoo_configs/maac.yml
    conf_entry: N60-M10
    budget: {N90-M10: 288000}
    wall_clock_cap_s: 600
  lia_maac:
    conf: zoo_configs/lia_maac.yml
    conf_entry: N60-M10
    budget: {N90-M10: 288000}
    wall_clock_cap_s: 600
  mappo:
    conf: zoo_configs/mappo.yml
    conf_entry: N60-M10
    budget: {N90-M10: 2250000}
    wall_clock_cap_s: 600
  lia_mappo:
    conf: zoo_configs/lia_mappo.yml
    conf_entry: N60-M10
    budget: {N90-M10: 2250000}
    wall_clock_cap_s: 600
