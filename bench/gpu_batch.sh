#!/usr/bin/env bash
# One device call: ceilings, elastic benchmark, logs into $OUT. Run after sourcing .gpu/b/install.sh.
set -o pipefail
export PYTHONUNBUFFERED=1
OUT=${OUT:-/tmp/out}
python bench/ceilings.py --device cuda:0 2>&1 | tee "$OUT/ceilings.json"
python bench/bench_elastic.py --device cuda:0 --sizes 100000 1000000 4000000 --warmup 5 --steps 30 \
  --csv "$OUT/bench_gpu.csv" 2>&1 | grep -v "^Module" | tee "$OUT/bench_gpu.log"
python validation/necking_study.py run --device cuda:0 --radius-counts 8 12 16 --time-scale 10 --frames 4 \
  --out "$OUT/necking" 2>&1 | grep -v "^Module" | tee "$OUT/necking.log"
tar czf "$OUT/necking.tgz" -C "$OUT" necking && rm -rf "$OUT/necking"
