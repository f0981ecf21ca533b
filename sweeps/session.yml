# What fits the 2-core working sessions, decided before it ran: the 11 algorithms of
# zoo_configs/ at N30-M5 and N60-M10, three training seeds, 100 held-out scenarios; LIA_MADDPG
# and LIA_MAPPO trained at N60-M10 also run at N30-M5, N100-M8 and N300-M10 (Table III).
# Ran over two sessions: seed 0 of every algorithm and seeds 1-2 of MAPPO / LIA_MAPPO in the
# first, seeds 1-2 of the other nine in the second (finished runs are skipped, so the same
# command continues the grid).
# Budgets: the yamls' n_timesteps, except LIA_MADDPG / MADDPG at N60-M10: 180k instead of 420k
# (validation NATU of the three expected-Q seeds plateaued at 150k-180k: policies/seeds/lia_maddpg-imitation-N60-M10.md).
# Wall-clock cap per run: 1200 s for LIA_MADDPG / MADDPG (about 210 timesteps/s at N60-M10 with
# two workers), 600 s for the others (two workers on the two cores: about as much CPU each).
# (The first pass ran with 420 s for every run; the runs it capped were continued from their
# checkpoints under these caps. Every run here reached its budget.) A cap is a safety net: a run
# that reaches it is left unfinished and resumed by the same command, never reported.
# dqn_mlp, ddpg_mlp, ppo_mlp: these runs were made as dqn, ddpg, ppo with the flat-MLP yamls of
# the time (now zoo_configs/*_mlp.yml) and relabelled (benchmarks/paper/relabel_runs.py) when
# zoo_configs/{dqn,ddpg,ppo}.yml took the per-task encoder (those: sweeps/session_fair.yml).
# lia_maddpg_dagger, lia_mappo_dagger (added in session 5): the shipped policies' recipes
# (zoo_configs/*_dagger.yml, layout v2, DAgger from the oracle then RL fine-tuning) at both
# training scales; their N60-M10 entry serves N30-M5 too, with max_tasks 10 so that the recipe's
# imitation scales (N60-M10, N45-M6, N150-M10, N240-M8) fit, and the RL budget scaled to the
# robots (LIA_MADDPG: 3000 swarm steps, 1000 of them with actor updates). The heuristics are the
# whole ladder (local_auction and cbaa added in session 5).
#
#   sb3-swarm sweep --spec sweeps/session.yml --runs-dir runs/session --workers 2
#   sb3-swarm report runs/session --out benchmarks/paper/session
name: session
seeds: [0, 1, 2]
scales: [N30-M5, N60-M10]
heuristics: [random, greedy, greedy_utility, local_auction, cbaa, oracle]
train: {eval_freq: 50000, eval_episodes: 5, save_freq: 100000}
eval: {scenarios: 100, first_seed: 100000}
scalability:
  - {train_scale: N60-M10, run_scales: [N30-M5, N100-M8, N300-M10], algorithms: [lia_maddpg, lia_mappo, lia_maddpg_dagger,
                                                                        lia_mappo_dagger]}
algorithms:
  lia_mappo_dagger:
    algo: lia_mappo
    conf: zoo_configs/lia_mappo_dagger.yml
    conf_entry: N60-M10
    budget: {N30-M5: 90000, N60-M10: 180000}
    wall_clock_cap_s: 3600
    env_kwargs: {max_tasks: 10}
  lia_maddpg_dagger:
    algo: lia_maddpg
    conf: zoo_configs/lia_maddpg_dagger.yml
    conf_entry: N60-M10
    budget: {N30-M5: 90000, N60-M10: 120000}
    wall_clock_cap_s: 3600
    env_kwargs: {max_tasks: 10}
  lia_maddpg:
    conf: zoo_configs/lia_maddpg.yml
    budget: {N30-M5: 90000, N60-M10: 180000}
    wall_clock_cap_s: 1200
  maddpg:
    conf: zoo_configs/maddpg.yml
    budget: {N30-M5: 90000, N60-M10: 180000}
    wall_clock_cap_s: 1200
  dqn_mlp:
    algo: dqn
    conf: zoo_configs/dqn_mlp.yml
    budget: {N30-M5: 600000, N60-M10: 900000}
    wall_clock_cap_s: 600
  ddpg_mlp:
    algo: ddpg
    conf: zoo_configs/ddpg_mlp.yml
    budget: {N30-M5: 150000, N60-M10: 300000}
    wall_clock_cap_s: 600
  ppo_mlp:
    algo: ppo
    conf: zoo_configs/ppo_mlp.yml
    budget: {N30-M5: 450000, N60-M10: 900000}
    wall_clock_cap_s: 600
  mappo:
    conf: zoo_configs/mappo.yml
    budget: {N30-M5: 900000, N60-M10: 1500000}
    wall_clock_cap_s: 600
  lia_mappo:
    conf: zoo_configs/lia_mappo.yml
    budget: {N30-M5: 900000, N60-M10: 1500000}
    wall_clock_cap_s: 600
  qmix:
    conf: zoo_configs/qmix.yml
    budget: {N30-M5: 270000, N60-M10: 360000}
    wall_clock_cap_s: 600
  linda_qmix:
    conf: zoo_configs/linda_qmix.yml
    budget: {N30-M5: 165000, N60-M10: 222000}
    wall_clock_cap_s: 600
  maac:
    conf: zoo_configs/maac.yml
    budget: {N30-M5: 105000, N60-M10: 192000}
    wall_clock_cap_s: 600
  lia_maac:
    conf: zoo_configs/lia_maac.yml
    budget: {N30-M5: 105000, N60-M10: 192000}
    wall_clock_cap_s: 600
