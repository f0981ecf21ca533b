# Two more training seeds of MAPPO and LIA_MAPPO (the cheapest pair of Table II) into the
# session's runs dir, so that one LIA / no-LIA pair has three seeds and its confidence
# intervals mean something; same budgets, caps and evaluation as sweeps/session.yml (seed 0
# is already there and is skipped).
#
#   sb3-swarm sweep --spec sweeps/session_seeds.yml --runs-dir runs/session --workers 2
name: session
seeds: [0, 1, 2]
scales: [N30-M5, N60-M10]
heuristics: [greedy, greedy_utility, oracle]
train: {eval_freq: 50000, eval_episodes: 5, save_freq: 100000}
eval: {scenarios: 100, first_seed: 100000}
scalability:
  - {train_scale: N60-M10, run_scales: [N30-M5, N100-M8, N300-M10], algorithms: [lia_mappo]}
algorithms:
  mappo:
    conf: zoo_configs/mappo.yml
    budget: {N30-M5: 900000, N60-M10: 1500000}
    wall_clock_cap_s: 600
  lia_mappo:
    conf: zoo_configs/lia_mappo.yml
    budget: {N30-M5: 900000, N60-M10: 1500000}
    wall_clock_cap_s: 600
