# The paper's grid (section 4, docs/design.md §6): every algorithm of zoo_configs/ trained at
# N = 30 / 60 / 90 with 10 training seeds, evaluated with and without policy improvement (+pi)
# on the standard held-out suite (100 scenarios from seed 100000); the N60-M10 models also
# run at N30-M5, N100-M8 and N300-M10 (the scalability test, Tables III / IV).
#
#   sb3-swarm sweep --spec sweeps/paper.yml --runs-dir runs/paper [--ray-address ADDR]
#   sb3-swarm report runs/paper --out report/paper
#
# Budgets, decided before any run (timesteps = robot transitions): N30-M5 and N60-M10 are
# the n_timesteps of zoo_configs/<algo>.yml as committed; N90-M10 has no yaml entry, so it
# trains with the N60-M10 entry (conf_entry) for the same number of swarm steps, i.e. 1.5 x
# the N60-M10 budget. The wall-clock cap (per run and attempt) only guards against a stuck
# run: a capped run is checkpointed and left unfinished, and the same command resumes it.
# Besides the paper's methods: the paper's own LIA_MADDPG (lia_maddpg_paper) and the MADDPG twins
# with the same critic inputs as each LIA_MADDPG entry (maddpg_paper, maddpg_extra: Table II
# then measures LIA alone), and the independent learners on a flat MLP (dqn_mlp, ddpg_mlp,
# ppo_mlp) beside those with the per-task encoder (dqn, ddpg, ppo).
# And the shipped policies' recipes (lia_maddpg_dagger, lia_mappo_dagger: DAgger from the oracle,
# then RL fine-tuning; max_tasks 10 so the recipe's imitation scales fit at every training scale).
# 19 algorithms x 3 scales x 10 seeds = 570 runs: a cluster's job, not a 2-core session's
# (see sweeps/session*.yml).
name: paper
seeds: 10
scales: [N30-M5, N60-M10, N90-M10]
heuristics: [random, greedy, greedy_utility, local_auction, cbaa, oracle]
train: {eval_freq: 25000, eval_episodes: 10, save_freq: 50000}   # validation seeds 90000+
eval: {scenarios: 100, first_seed: 100000}
scalability:
  - {train_scale: N60-M10, run_scales: [N30-M5, N100-M8, N300-M10]}
algorithms:
  lia_mappo_dagger:
    algo: lia_mappo
    conf: zoo_configs/lia_mappo_dagger.yml
    conf_entry: N60-M10
    budget: {N30-M5: 90000, N60-M10: 180000, N90-M10: 270000}
    wall_clock_cap_s: 14400
    env_kwargs: {max_tasks: 10}
  lia_maddpg_dagger:
    algo: lia_maddpg
    conf: zoo_configs/lia_maddpg_dagger.yml
    conf_entry: N60-M10
    budget: {N30-M5: 90000, N60-M10: 120000, N90-M10: 180000}
    wall_clock_cap_s: 14400
    env_kwargs: {max_tasks: 10}
  lia_maddpg:
    conf: zoo_configs/lia_maddpg.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 90000, N60-M10: 420000, N90-M10: 630000}
    wall_clock_cap_s: 14400
  maddpg:
    conf: zoo_configs/maddpg.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 90000, N60-M10: 300000, N90-M10: 450000}
    wall_clock_cap_s: 14400
  lia_maddpg_paper:
    algo: lia_maddpg
    conf: zoo_configs/lia_maddpg_paper.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 90000, N60-M10: 420000, N90-M10: 630000}
    wall_clock_cap_s: 14400
  maddpg_paper:
    algo: lia_maddpg
    conf: zoo_configs/lia_maddpg_paper.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 90000, N60-M10: 420000, N90-M10: 630000}
    wall_clock_cap_s: 14400
    hyperparams: {critic_input: joint}
  maddpg_extra:
    algo: lia_maddpg
    conf: zoo_configs/maddpg.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 90000, N60-M10: 300000, N90-M10: 450000}
    wall_clock_cap_s: 14400
    hyperparams: {critic_competition: true}
  dqn:
    conf: zoo_configs/dqn.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 600000, N60-M10: 900000, N90-M10: 1350000}
    wall_clock_cap_s: 14400
  dqn_mlp:
    algo: dqn
    conf: zoo_configs/dqn_mlp.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 600000, N60-M10: 900000, N90-M10: 1350000}
    wall_clock_cap_s: 14400
  ddpg:
    conf: zoo_configs/ddpg.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 150000, N60-M10: 300000, N90-M10: 450000}
    wall_clock_cap_s: 14400
  ddpg_mlp:
    algo: ddpg
    conf: zoo_configs/ddpg_mlp.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 150000, N60-M10: 300000, N90-M10: 450000}
    wall_clock_cap_s: 14400
  ppo:
    conf: zoo_configs/ppo.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 450000, N60-M10: 900000, N90-M10: 1350000}
    wall_clock_cap_s: 14400
  ppo_mlp:
    algo: ppo
    conf: zoo_configs/ppo_mlp.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 450000, N60-M10: 900000, N90-M10: 1350000}
    wall_clock_cap_s: 14400
  mappo:
    conf: zoo_configs/mappo.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 900000, N60-M10: 1500000, N90-M10: 2250000}
    wall_clock_cap_s: 14400
  lia_mappo:
    conf: zoo_configs/lia_mappo.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 900000, N60-M10: 1500000, N90-M10: 2250000}
    wall_clock_cap_s: 14400
  qmix:
    conf: zoo_configs/qmix.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 270000, N60-M10: 360000, N90-M10: 540000}
    wall_clock_cap_s: 14400
  linda_qmix:
    conf: zoo_configs/linda_qmix.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 165000, N60-M10: 222000, N90-M10: 333000}
    wall_clock_cap_s: 14400
  maac:
    conf: zoo_configs/maac.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 105000, N60-M10: 192000, N90-M10: 288000}
    wall_clock_cap_s: 14400
  lia_maac:
    conf: zoo_configs/lia_maac.yml
    conf_entry: N60-M10              # for N90-M10
    budget: {N30-M5: 105000, N60-M10: 192000, N90-M10: 288000}
    wall_clock_cap_s: 14400
