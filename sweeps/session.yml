# What fits one 2-core working session: the algorithms of sweeps/paper.yml at N30-M5 and
# N60-M10, one training seed, the yamls' budgets, 100 held-out scenarios, and the N60-M10
# models also run at N30-M5, N100-M8 and N300-M10. About 1.5-2 hours on 2 idle cores (an estimate
# from the yamls' measured budgets, not timed end to end);
# a second invocation continues where the first stopped.
#
#   sb3-swarm sweep --spec sweeps/session.yml --runs-dir runs/session --workers 2
#   sb3-swarm report runs/session --out report/session
name: session
seeds: [0]
scales: [N30-M5, N60-M10]
heuristics: [greedy, greedy_utility, oracle]
train: {eval_freq: 25000, eval_episodes: 5, save_freq: 50000}
eval: {scenarios: 100, first_seed: 100000}
scalability:
  - {train_scale: N60-M10, run_scales: [N30-M5, N100-M8, N300-M10]}
algorithms:
  lia_maddpg:
    conf: zoo_configs/lia_maddpg.yml
    budget: {N30-M5: 90000, N60-M10: 420000}
    wall_clock_cap_s: 3600
  maddpg:
    conf: zoo_configs/maddpg.yml
    budget: {N30-M5: 90000, N60-M10: 300000}
    wall_clock_cap_s: 3600
  dqn:
    conf: zoo_configs/dqn.yml
    budget: {N30-M5: 150000, N60-M10: 300000}
    wall_clock_cap_s: 2400
  ddpg:
    conf: zoo_configs/ddpg.yml
    budget: {N30-M5: 150000, N60-M10: 300000}
    wall_clock_cap_s: 2400
  ppo:
    conf: zoo_configs/ppo.yml
    budget: {N30-M5: 450000, N60-M10: 900000}
    wall_clock_cap_s: 2400
  mappo:
    conf: zoo_configs/mappo.yml
    budget: {N30-M5: 900000, N60-M10: 1500000}
    wall_clock_cap_s: 2400
  lia_mappo:
    conf: zoo_configs/lia_mappo.yml
    budget: {N30-M5: 900000, N60-M10: 1500000}
    wall_clock_cap_s: 2400
# Added by another helper (zoo_configs/{qmix,linda_qmix,maac,lia_maac}.yml); uncomment with
# budgets from those yamls once they are committed (Table II then also compares lia_maac vs maac).
#  qmix:
#    conf: zoo_configs/qmix.yml
#    budget: {N30-M5: TODO, N60-M10: TODO}
#    wall_clock_cap_s: 2400
#  linda_qmix:
#    conf: zoo_configs/linda_qmix.yml
#    budget: {N30-M5: TODO, N60-M10: TODO}
#    wall_clock_cap_s: 2400
#  maac:
#    conf: zoo_configs/maac.yml
#    budget: {N30-M5: TODO, N60-M10: TODO}
#    wall_clock_cap_s: 2400
#  lia_maac:
#    conf: zoo_configs/lia_maac.yml
#    budget: {N30-M5: TODO, N60-M10: TODO}
#    wall_clock_cap_s: 2400
