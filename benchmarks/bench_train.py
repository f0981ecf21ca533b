"""LIA_MADDPG gradient-step cost vs N per critic input (python benchmarks/bench_train.py)."""

from sb3_swarm.bench.train_speed import main

if __name__ == "__main__":
    main()
