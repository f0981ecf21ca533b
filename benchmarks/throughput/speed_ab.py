"""One tree's training throughput, for before/after comparisons: the learner benchmark of this
checkout run on whatever ``sb3_swarm`` is first on ``PYTHONPATH`` (an older tree works too).

python benchmarks/throughput/speed_ab.py OUT.json SCALES ALGOS [STEPS]
"""
import importlib.util
import json
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "sb3_swarm" / "bench" / "learner_speed.py"
spec = importlib.util.spec_from_file_location("learner_speed", BENCH)
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)

import sb3_swarm  # noqa: E402  (the tree measured)

rows = module.run_learner_benchmark(scales=tuple(sys.argv[2].split(",")), algos=tuple(sys.argv[3].split(",")),
                                    steps=int(sys.argv[4]) if len(sys.argv) > 4 else 30)
json.dump({"tree": sb3_swarm.__file__, "rows": rows}, open(sys.argv[1], "w"), indent=1)
print(module.format_learner_table(rows))
