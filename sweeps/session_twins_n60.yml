# Table II at N60-M10 with LIA alone, for the project's LIA_MADDPG: maddpg_extra is
# zoo_configs/maddpg.yml with critic_competition: true, the same critic inputs as lia_maddpg's
# besides LIA (see sweeps/session_twins.yml). Three training seeds and the session's MADDPG
# budget at N60-M10 (180k, sweeps/session.yml), layout v1 as the rest of the session. Run when
# the machine was quiet at the end of the session; the paper's pair (lia_maddpg_paper,
# maddpg_paper) at N60-M10 and every twin at N90-M10 are left for a later session.
#
#   sb3-swarm sweep --spec sweeps/session_twins_n60.yml --runs-dir runs/session --workers 2
name: session
seeds: [0, 1, 2]
scales: [N60-M10]
heuristics: [random, greedy, greedy_utility, local_auction, cbaa, oracle]
train: {eval_freq: 50000, eval_episodes: 5, save_freq: 100000}
eval: {scenarios: 100, first_seed: 100000}
algorithms:
  maddpg_extra:
    algo: lia_maddpg
    conf: zoo_configs/maddpg.yml
    budget: {N60-M10: 180000}
    wall_clock_cap_s: 7200
    hyperparams: {critic_competition: true}
    env_kwargs: {obs_layout: v1}
