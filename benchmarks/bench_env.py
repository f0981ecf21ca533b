"""Env speed benchmark (issue 2): ``python benchmarks/bench_env.py [--sizes 30 300 1000] [--quick]``.

A thin entry point over :func:`sb3_swarm.bench.env_speed.run_env_benchmark`; see that module
for what is measured and against which references.
"""

from sb3_swarm.bench.env_speed import main

if __name__ == "__main__":
    main()
