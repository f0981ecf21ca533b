#!/bin/bash
# Training throughput of an older tree (git worktree OLD) and of this checkout, one after the other on
# core 0, alone: benchmarks/throughput/before_after.sh OLD OUT_DIR
set -euo pipefail
OLD=$1; OUT=$2; HERE=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$OUT"
for tree in old new; do
  if [ $tree = old ]; then P=$OLD; else P=$HERE; fi
  PYTHONPATH=$P taskset -c 0 python "$HERE/benchmarks/throughput/speed_ab.py" "$OUT/${tree}_n60.json" \
    N60-M10 lia_maddpg,maddpg,lia_mappo,maac,lia_maac,qmix,linda_qmix 20
  PYTHONPATH=$P taskset -c 0 python "$HERE/benchmarks/throughput/speed_ab.py" "$OUT/${tree}_scales.json" \
    N30-M5,N300-M10 lia_maddpg,lia_mappo 10
  uptime
done
