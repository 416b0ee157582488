#!/usr/bin/env bash
# One device call: ceilings, elastic benchmark, logs into $OUT. Run after sourcing .gpu/b/install.sh.
set -o pipefail
export PYTHONUNBUFFERED=1
OUT=${OUT:-/tmp/out}
python bench/ceilings.py --device cuda:0 2>&1 | tee "$OUT/ceilings.json"
python bench/bench_elastic.py --device cuda:0 --sizes 100000 1000000 4000000 --warmup 5 --steps 30 \
  --csv "$OUT/bench_gpu.csv" 2>&1 | grep -v "^Module" | tee "$OUT/bench_gpu.log"
