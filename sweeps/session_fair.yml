# Table I with fair independent learners: SB3's own DQN, DDPG and PPO with the per-task encoder
# every MARL method of this project has (zoo_configs/{dqn,ddpg,ppo}.yml, through
# policy_kwargs=dict(features_extractor_class=PerTaskExtractor)); their flat-MLP runs are the
# dqn_mlp, ddpg_mlp, ppo_mlp rows of sweeps/session.yml. Same grid as that spec: N30-M5 and
# N60-M10, three training seeds, the budgets of the *_mlp entries (dqn: measured to plateau at
# about 600k at N30-M5, zoo_configs/dqn.yml; ddpg, ppo: they do not learn, so no plateau), layout
# v1 observations as every other run of the session. wall_clock_cap_s is a safety net: a run
# that reaches it is left unfinished and resumed by the same command. Runs in order dqn, ddpg,
# ppo; what a session does not finish, the next one continues.
#
#   sb3-swarm sweep --spec sweeps/session_fair.yml --runs-dir runs/session --workers 1
#   sb3-swarm report runs/session --out benchmarks/paper/session --copy-data
name: session
seeds: [0, 1, 2]
scales: [N30-M5, N60-M10]
heuristics: [random, greedy, greedy_utility, local_auction, cbaa, oracle]
train: {eval_freq: 50000, eval_episodes: 5, save_freq: 100000}
eval: {scenarios: 100, first_seed: 100000}
algorithms:
  dqn:
    conf: zoo_configs/dqn.yml
    budget: {N30-M5: 600000, N60-M10: 900000}
    wall_clock_cap_s: 7200
    env_kwargs: {obs_layout: v1}
  ddpg:
    conf: zoo_configs/ddpg.yml
    budget: {N30-M5: 150000, N60-M10: 300000}
    wall_clock_cap_s: 7200
    env_kwargs: {obs_layout: v1}
  ppo:
    conf: zoo_configs/ppo.yml
    budget: {N30-M5: 450000, N60-M10: 900000}
    wall_clock_cap_s: 7200
    env_kwargs: {obs_layout: v1}
