# A tiny sweep for the tests (tests/test_sweep.py): 2 algorithms, 1 scale, 2 seeds, a few
# hundred timesteps, 5 held-out scenarios, on local Ray. Budgets are far too small to learn:
# it checks the machinery, not the methods.
name: ci
seeds: 2
scales: [N6-M2]
env_kwargs: {max_cycles: 20}
heuristics: [greedy, greedy_utility, oracle]
train: {eval_freq: 120, eval_episodes: 1, save_freq: 120}
eval: {scenarios: 5, first_seed: 100000}
algorithms:
  lia_maddpg:
    conf: zoo_configs/lia_maddpg.yml
    conf_entry: N30-M5
    budget: 240
    wall_clock_cap_s: 300
    hyperparams: {learning_starts: 60, batch_size: 4, buffer_size: 2000}
  maddpg:
    conf: zoo_configs/maddpg.yml
    conf_entry: N30-M5
    budget: 240
    wall_clock_cap_s: 300
    hyperparams: {learning_starts: 60, batch_size: 4, buffer_size: 2000}
scalability:
  - {train_scale: N6-M2, run_scales: [N9-M2]}
