# Table II with the difference reward at N60-M10 (issue 21): LIA_MADDPG against its twin with
# the same other critic inputs (maddpg_extra: the joint critic, the chosen task's features and
# the closer competitors), both trained with reward_mode: difference (zoo_configs/lia_maddpg_scratch.yml;
# zoo_configs/maddpg.yml with the same reward). Budget: the N60-M10 budget of sweeps/paper.yml
# (180,000 timesteps), decided before the runs; layout v2. The N30-M5 table is
# sweeps/session_difference.yml.
#
#   sb3-swarm sweep --spec sweeps/session_difference_n60.yml --runs-dir runs/difference_n60 --workers 1
#   sb3-swarm report runs/difference_n60 --out benchmarks/paper/difference_n60 --copy-data
name: difference_n60
seeds: [0, 1, 2]
scales: [N60-M10]
heuristics: [greedy, greedy_utility, local_auction]
train: {eval_freq: 60000, eval_episodes: 20}
eval: {scenarios: 100, first_seed: 100000}
algorithms:
  lia_maddpg_difference:
    algo: lia_maddpg
    conf: zoo_configs/lia_maddpg_scratch.yml
    budget: {N60-M10: 180000}
    wall_clock_cap_s: 5400
  maddpg_extra_difference:
    algo: lia_maddpg
    conf: zoo_configs/maddpg.yml
    budget: {N60-M10: 180000}
    wall_clock_cap_s: 5400
    hyperparams: {critic_competition: true}
    env_kwargs: {reward_mode: difference}
