#!/usr/bin/env bash
# GPU batches (each fits one device call of 600 s). Run after sourcing .gpu/b/install.sh, or with
# PYTHONPATH=/tmp/wsph/site:$PWD on a warm machine.  Usage: bash bench/gpu_batch.sh A|B|...|Z|AB
# Every piece has its own timeout and writes into $OUT as it goes, so a cut-off call still returns data.
# (Batches before session 6 ran scenes/taylor_bar.py with its old defaults, --face wall --reference-interval 1.)
set -o pipefail
export PYTHONUNBUFFERED=1
export WARP_CACHE_PATH=${WARP_CACHE_PATH:-/tmp/wsph/cache}   # compiled kernels survive between warm calls
OUT=${OUT:-/tmp/out}
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > "$OUT/gpu.txt" 2>&1
q() { grep -v "^Module\|^Warp\|^   " ; }
# the device returns only a few files per call: pack every run folder (no checkpoints, no PNGs) into one archive
pack() { (cd "$OUT" && ls -d */ >/dev/null 2>&1 && tar czf runs.tgz.part --exclude='*.png' --exclude='checkpoint.npz' \
  --exclude='runs.tgz*' */ && mv runs.tgz.part runs.tgz); }
# batches P, R, S: runs kept in gpu_runs/ (resumed from their checkpoints on a warm machine), BUDGET seconds a call;
# run1 NAME CMD... skips a completed run and gives the rest of the budget to the next one
resumable() { d=gpu_runs; mkdir -p $d; end=$((SECONDS + ${BUDGET:-540})); }
# session 8: the hub's step at dx = 0.5 mm profiled (phases; extra arguments, e.g. --cprofile, go to bench_scene.py)
hub_profile() { local t=$1; shift; timeout $t python bench/bench_scene.py complex_die_forging --device cuda:0 --dx 5e-4 \
  --time-scale 100 --ghost-dies --warmup 5 --steps 20 "$@" --json "$OUT/bench_hub_dx0.5.json" > "$OUT/bench_hub.log" 2>&1; }
# a shuffled 1e6 block with and without periodic re-sorting (one re-sort in the warm-up, none in the 9 timed steps)
resort_bench() { for r in 10 0; do
    timeout 70 python bench/bench_elastic.py --device cuda:0 --plastic --sizes 1000000 --shuffle --warmup 11 \
      --reorder-every $r --steps 9 --csv "$1" 2>&1 | q | tee -a "$OUT/bench.log"
  done; }
left() { echo $((end - SECONDS)); }
run1() { local name=$1; shift; [ -f $d/$name/summary.json ] && grep -q '"completed"' $d/$name/summary.json && return
  local t=$(left); [ $t -lt 30 ] && return; local r=""; [ -f $d/$name/checkpoint.npz ] && r="--resume"
  timeout $t "$@" --frames 0 --quiet --checkpoint-minutes 1 --out $d/$name $r >> $d/$name.log 2>&1; }
# the hub with a tangent plane on each die and the P-30 floor at 0.5 dx (batches Z, AB), at spacing $1 [m]
hub2() { run1 hub2_dx${1}_floor0.5 python scenes/complex_die_forging.py --device cuda:0 --dx $1 --time-scale 100 \
    --ghost-dies --cfl-floor 0.5 --history-every 50; }
# runs resumed from checkpoints carried up as .gpu/ckpt/ckpt_NAME.tgz.part-* (batches AB, AC)
# (session 16: or committed, as validation/checkpoints/ckpt_NAME.tgz, for they are what a new machine gets of a run;
# .gpu/ckpt's, fresher, when both hold NAME)
restore_ckpt() { local c n src; for c in .gpu/ckpt/ckpt_*.tgz.part-aa validation/checkpoints/ckpt_*.tgz; do [ -f "$c" ] || continue
    n=$(basename "$c"); n=${n#ckpt_}; n=${n%.part-aa}; n=${n%.tgz}
    [ -f $d/$n/checkpoint.npz ] && continue
    src=".gpu/ckpt/ckpt_$n.tgz.part-*"; [ -f .gpu/ckpt/ckpt_$n.tgz.part-aa ] || src=validation/checkpoints/ckpt_$n.tgz
    cat $src | tar xz -C $d && echo "resumed $n from $src"
  done; }
# every run folder back as NAME.tgz (no checkpoints, no frames); an unfinished run's checkpoint and history as
# $OUT/ckpt_NAME.tgz.part-aa, -ab, ... (15 MiB parts), to be kept in .gpu/ckpt/ and carried up next session
send_back() { tail -n 3 $d/*.log > "$OUT/tails.txt"
  for r in $d/*/; do n=$(basename "$r")
    (cd $d && tar czf "$OUT/$n.tgz" --exclude='checkpoint.npz' --exclude='*.vtu' "$n" "$n.log")
    if [ -f $r/checkpoint.npz ] && ! grep -qs '"completed"' $r/summary.json; then
      (cd $d && tar cz "$n/checkpoint.npz" "$n/history.csv" | split -b 15M - "$OUT/ckpt_$n.tgz.part-"); fi
  done; }
# the necking bar at r0/$1, time scale $2, with the P-30 floor at 0.5 dx when $3 is given (batches AB, AC)
necking() { run1 necking_n$1_ts$2$3 python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/$1)") \
    --time-scale $2 ${3:+--cfl-floor 0.5}; }
# the necking bar at r0/$1, layers at ratio $2 of dx, time scale $3, 4 lanes (batches AF, AG, AH); $4 suffixes the name
necking_af() { run1 necking_n$1_ts$3_graded$2$4 python scenes/necking_bar.py --device cuda:0 \
    --dx $(python -c "print(6.413e-3/$1)") --time-scale $3 --midplane-refinement $2 --refined-length 3.2065e-3 \
    --refinement-ramp 6.413e-3 --neighbour-lanes 4 --history-every 50; }
case "$1" in
A)  # ceilings, elasto-plastic block benchmark, necking resolution study
  timeout 60 python bench/ceilings.py --device cuda:0 2>&1 | tee "$OUT/ceilings.json"
  timeout 200 python bench/bench_elastic.py --device cuda:0 --plastic --sizes 100000 1000000 4000000 \
    --warmup 5 --steps 30 --csv "$OUT/bench_gpu.csv" 2>&1 | q | tee "$OUT/bench_gpu.log"
  for n in 8 12 16 24; do   # dx = r0/n, r0 = 6.413 mm; direct scene calls so that timeout stops the run itself
    dx=$(python -c "print(6.413e-3/$n)")
    left=$((570 - SECONDS)); [ $left -lt 30 ] && break
    timeout $left python scenes/necking_bar.py --device cuda:0 --dx $dx --time-scale 10 --frames 4 --quiet \
      --out "$OUT/necking/n$n" 2>&1 | q | tee -a "$OUT/necking.log"
  done
  tar czf "$OUT/necking.tgz" -C "$OUT" necking && rm -rf "$OUT/necking" ;;
B)  # issue 8 checks: soak, determinism, memory limit; plate forging at dx = 2 mm, three frictions
  timeout 60 python validation/gpu_checks.py determinism --device cuda:0 2>&1 | q | tee "$OUT/determinism.json"
  timeout 90 python validation/gpu_checks.py memory --device cuda:0 2>&1 | q | tee "$OUT/memory.json"
  timeout 150 python validation/gpu_checks.py soak --device cuda:0 --steps 100000 --out "$OUT/soak" 2>&1 | q | tee "$OUT/soak.log"
  for mu in 0 0.1 0.3; do
    timeout 90 python scenes/plate_forging.py --device cuda:0 --dx 2e-3 --time-scale 100 --mu $mu --no-ghost-dies --frames 4 \
      --quiet --out "$OUT/plate_dx2_mu$mu" 2>&1 | q | tee -a "$OUT/plate.log"
  done
  tar czf "$OUT/plate.tgz" -C "$OUT" $(cd "$OUT" && ls -d plate_dx2_*) && rm -rf "$OUT"/plate_dx2_* ;;
C)  # after batch A/B: the finest necking run (history only), the real memory limit, Taylor bar r/8
  timeout 240 python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/16)") --time-scale 10 \
    --frames 0 --quiet --out "$OUT/necking_n16" 2>&1 | q | tee "$OUT/necking_n16.log"
  rm -f "$OUT/necking_n16/checkpoint.npz"
  timeout 60 python validation/gpu_checks.py memory --device cuda:0 2>&1 | q | tee "$OUT/memory.json"
  left=$((560 - SECONDS)); [ $left -gt 30 ] && timeout $left python scenes/taylor_bar.py --device cuda:0 \
    --dx $(python -c "print(3.2e-3/8)") --frames 0 --no-snapshots --quiet --out "$OUT/taylor_n8" 2>&1 | q | tee "$OUT/taylor_n8.log"
  rm -f "$OUT/taylor_n8/checkpoint.npz" ;;
D)  # next: the necking bar slow and fine (histories only), the Taylor bar at three resolutions
  for spec in "16 3" "12 3" "16 1"; do set -- $spec
    left=$((570 - SECONDS)); [ $left -lt 60 ] && break
    timeout $left python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/$1)") --time-scale $2 \
      --frames 0 --quiet --out "$OUT/necking_n$1_ts$2" 2>&1 | q | tee -a "$OUT/necking.log"
    rm -f "$OUT/necking_n$1_ts$2/checkpoint.npz"
  done ;;
E)  # Taylor bar at 4, 8, 16 particles across the radius (histories and summaries only)
  for n in 4 8 16; do
    left=$((570 - SECONDS)); [ $left -lt 30 ] && break
    timeout $left python scenes/taylor_bar.py --device cuda:0 --dx $(python -c "print(3.2e-3/$n)") --frames 0 \
      --no-snapshots --quiet --out "$OUT/taylor_n$n" 2>&1 | q | tee -a "$OUT/taylor.log"
    rm -f "$OUT/taylor_n$n/checkpoint.npz"
  done ;;
F)  # session 3, after the mirror-image fix: plate with ghost dies at dx = 2 mm (mu 0 at time scale 30, mu 0.1 and
    # 0.3 at 100), the Taylor bar x3, the necking bar r0/16 and r0/12 at time scale 10 (histories and summaries only)
  timeout 200 python scenes/plate_forging.py --device cuda:0 --dx 2e-3 --time-scale 30 --mu 0 --ghost-dies --frames 0 \
    --quiet --out "$OUT/plate_dx2_ghost_mu0_ts30" 2>&1 | q | tee -a "$OUT/plate.log"
  bash "$0" E
  for mu in 0.1 0.3; do
    left=$((585 - SECONDS)); [ $left -lt 30 ] && break
    timeout $((left < 90 ? left : 90)) python scenes/plate_forging.py --device cuda:0 --dx 2e-3 --time-scale 100 --mu $mu \
      --ghost-dies --frames 0 --quiet --out "$OUT/plate_dx2_ghost_mu$mu" 2>&1 | q | tee -a "$OUT/plate.log"
  done
  for n in 16 12; do
    left=$((585 - SECONDS)); [ $left -lt 60 ] && break
    timeout $left python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/$n)") --time-scale 10 \
      --frames 0 --quiet --out "$OUT/necking_n$n" 2>&1 | q | tee -a "$OUT/necking.log"
  done
  rm -f "$OUT"/*/checkpoint.npz ;;
G)  # session 3: the plate (ghost dies, frictionless) at dx = 1.33 mm; the hub dies at dx = 1 mm (P-30 floor 0.5 dx)
  timeout 300 python scenes/plate_forging.py --device cuda:0 --dx 1.333e-3 --time-scale 100 --mu 0 --ghost-dies \
    --frames 0 --quiet --out "$OUT/plate_dx1.33_ghost_mu0" 2>&1 | q | tee -a "$OUT/plate.log"
  rm -f "$OUT/plate_dx1.33_ghost_mu0/checkpoint.npz"
  left=$((585 - SECONDS)); [ $left -gt 30 ] && timeout $left python scenes/complex_die_forging.py --device cuda:0 --dx 1e-3 \
    --time-scale 100 --cfl-floor 0.5 --frames 0 --no-snapshots --quiet --out "$OUT/hub_dx1mm" 2>&1 | q | tee -a "$OUT/hub.log"
  rm -f "$OUT/hub_dx1mm/checkpoint.npz" ;;
I)  # session 4: the ghost-die plate at dx = 2 mm (mu 0 at time scale 30; mu 0.1, 0.3 at 100), then the necking bar
    # after the mirror-image fix: r0/16 and r0/12 at time scale 10, r0/16 at 3 (histories and summaries only)
  timeout 200 python scenes/plate_forging.py --device cuda:0 --dx 2e-3 --time-scale 30 --mu 0 --ghost-dies --frames 0 \
    --quiet --out "$OUT/plate_dx2_ghost_mu0_ts30" 2>&1 | q | tee -a "$OUT/plate.log"
  for mu in 0.1 0.3; do
    timeout 100 python scenes/plate_forging.py --device cuda:0 --dx 2e-3 --time-scale 100 --mu $mu \
      --ghost-dies --frames 0 --quiet --out "$OUT/plate_dx2_ghost_mu$mu" 2>&1 | q | tee -a "$OUT/plate.log"
  done
  for spec in "16 10" "12 10" "16 3"; do set -- $spec
    left=$((585 - SECONDS)); [ $left -lt 40 ] && break
    timeout $left python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/$1)") --time-scale $2 \
      --frames 0 --quiet --out "$OUT/necking_n$1_ts$2" 2>&1 | q | tee -a "$OUT/necking.log"
  done
  rm -f "$OUT"/*/checkpoint.npz ;;
J)  # session 4, second call: necking r0/12 at time scale 3, r0/16 at 1; the ghost-die plate at dx = 1.33 mm
  for spec in "12 3" "16 1"; do set -- $spec
    left=$((585 - SECONDS)); [ $left -lt 40 ] && break
    timeout $left python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/$1)") --time-scale $2 \
      --frames 0 --quiet --out "$OUT/necking_n$1_ts$2" 2>&1 | q | tee -a "$OUT/necking.log"
  done
  rm -f "$OUT"/*/checkpoint.npz ;;
K)  # session 4: the ghost-die plate at dx = 2 mm, frictionless at time scale 30, then mu 0.3 at time scale 100
  timeout 400 python scenes/plate_forging.py --device cuda:0 --dx 2e-3 --time-scale 30 --mu 0 --ghost-dies --frames 0 \
    --quiet --out "$OUT/plate_dx2_ghost_mu0_ts30" 2>&1 | q | tee -a "$OUT/plate.log"; pack
  left=$((585 - SECONDS)); [ $left -gt 30 ] && timeout $left python scenes/plate_forging.py --device cuda:0 --dx 2e-3 \
    --time-scale 100 --mu 0.3 --ghost-dies --frames 0 --quiet --out "$OUT/plate_dx2_ghost_mu0.3" 2>&1 | q | tee -a "$OUT/plate.log"
  pack ;;
L)  # session 4: the ghost-die plate at dx = 2 mm, mu 0.1 at time scale 100; the necking bar r0/16 at time scale 3
  timeout 200 python scenes/plate_forging.py --device cuda:0 --dx 2e-3 --time-scale 100 --mu 0.1 --ghost-dies --frames 0 \
    --quiet --out "$OUT/plate_dx2_ghost_mu0.1" 2>&1 | q | tee -a "$OUT/plate.log"; pack
  left=$((${BUDGET:-585} - SECONDS)); [ $left -gt 30 ] && timeout $left python scenes/necking_bar.py --device cuda:0 \
    --dx $(python -c "print(6.413e-3/16)") --time-scale 3 --frames 0 --quiet --out "$OUT/necking_n16_ts3" 2>&1 | q | tee -a "$OUT/necking.log"
  pack ;;
M)  # session 5 (after the friction cap and the ghost-die work fix): the ghost-die plate at dx = 2 mm with friction
  for mu in 0.1 0.3; do
    timeout 200 python scenes/plate_forging.py --device cuda:0 --dx 2e-3 --time-scale 100 --mu $mu --ghost-dies --frames 0 \
      --quiet --out "$OUT/plate_dx2_ghost_mu$mu" 2>&1 | q | tee -a "$OUT/plate.log"; pack
  done
  left=$((585 - SECONDS)); [ $left -gt 30 ] && timeout $left python scenes/complex_die_forging.py --device cuda:0 --dx 1e-3 \
    --time-scale 100 --ghost-dies --frames 0 --no-snapshots --quiet --out "$OUT/hub_dx1mm_ghost" 2>&1 | q | tee -a "$OUT/hub.log"
  pack ;;
N)  # session 5: the necking bar r0/16 at time scale 1 in pieces (--resume from the checkpoint carried in necking_ts1/):
    # call with carry ["necking_ts1"] after copying the returned folder there; each call adds ~560 s
  d=necking_ts1; mkdir -p $d
  r=""; [ -f $d/checkpoint.npz ] && r="--resume"
  timeout 560 python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/16)") --time-scale 1 --frames 0 \
    --quiet --checkpoint-minutes 2 --out $d $r 2>&1 | q | tee -a "$OUT/necking.log"
  cp -r $d "$OUT/" ;;
O)  # session 5: independent runs side by side on the one GPU (each process is launch-bound at these sizes), resumed
    # from gpu_runs/ (git-ignored, kept on a warm machine) when called again; BUDGET seconds per call (default 560)
  d=gpu_runs; mkdir -p $d; B=${BUDGET:-560}
  job() { local name=$1; shift; local r=""; [ -f $d/$name/checkpoint.npz ] && r="--resume"
    [ -f $d/$name/summary.json ] && grep -q '"completed"' $d/$name/summary.json && return
    timeout $B "$@" --frames 0 --quiet --checkpoint-minutes 1 --out $d/$name $r >> $d/$name.log 2>&1; }
  necking() { job necking_n$1_ts$2 python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/$1)") \
    --time-scale $2; }
  necking 16 1 & necking 20 3 & necking 16 3 & necking 12 3 &
  for dx in 1.25 1.0; do job hub_dx${dx}_ghost python scenes/complex_die_forging.py --device cuda:0 --dx ${dx}e-3 \
    --time-scale 100 --ghost-dies & done
  (for n in 8 12 16; do for sec in rings square; do
     job taylor_ghost_${sec}_n$n python scenes/taylor_bar.py --device cuda:0 --dx $(python -c "print(3.2e-3/$n)") \
       --face ghost --section $sec --no-snapshots; done; done) &
  wait
  nvidia-smi --query-gpu=utilization.gpu,memory.used --format=csv >> "$OUT/gpu.txt"
  tail -n 3 $d/*.log > "$OUT/tails.txt"
  (cd $d && tar czf "$OUT/runs.tgz" --exclude='checkpoint.npz' --exclude='*.png' *)
  [ -f $d/necking_n16_ts1/checkpoint.npz ] && (cd $d && tar czf "$OUT/ckpt_necking_n16_ts1.tgz" necking_n16_ts1/checkpoint.npz) ;;
P)  # session 6: one process at a time (processes side by side only time-slice the GPU: batch O ran each ~10x slower).
    # Call with BUDGET = seconds this call may use (500 on the call that also installs: the 600 s limit counts the
    # install); the runs resume from gpu_runs/ on a warm machine, and each call packs what it has before it returns.
  resumable
  for n in 8 12 16; do run1 taylor_ghost_tl_n$n python scenes/taylor_bar.py --device cuda:0 \
    --dx $(python -c "print(3.2e-3/$n)") --face ghost --reference-interval 0 --no-snapshots; done
  run1 hub_dx1.0_ghost python scenes/complex_die_forging.py --device cuda:0 --dx 1e-3 --time-scale 100 --ghost-dies
  for n in 24 32; do run1 necking_n${n}_ts10 python scenes/necking_bar.py --device cuda:0 \
    --dx $(python -c "print(6.413e-3/$n)") --time-scale 10; done
  tail -n 2 $d/*.log > "$OUT/tails.txt"
  (cd $d && tar czf "$OUT/runs.tgz" --exclude='checkpoint.npz' --exclude='*.png' *) ;;
Q)  # session 6, issue 7: the benchmark before (session 5's code, carried as .gpu/base/base.tgz: carry [".gpu/base"])
    # and after (stage graph, one host synchronisation per step, neighbour-major lists); the ceilings of this card;
    # the graph-replay identity check. Small blocks (validation-run sizes) with more timed steps.
  timeout 60 python bench/ceilings.py --device cuda:0 2>&1 | q | tee "$OUT/ceilings.json"
  timeout 60 python validation/gpu_checks.py graph --device cuda:0 2>&1 | q | tee "$OUT/graph_check.json"
  base=/tmp/wsph/base; rm -rf $base; mkdir -p $base; [ -f .gpu/base/base.tgz ] && tar xzf .gpu/base/base.tgz -C $base
  two() { local tag=$1 big=$2; shift 2; local left=$((${BUDGET:-540} - SECONDS)); [ $left -lt 40 ] && return
    timeout $left python "$@" --device cuda:0 --plastic --sizes 4096 32768 --warmup 20 --steps 300 \
      --csv "$OUT/bench_$tag.csv" 2>&1 | q | tee -a "$OUT/bench.log"; left=$((${BUDGET:-540} - SECONDS))
    [ $left -gt 40 ] && timeout $left python "$@" --device cuda:0 --plastic --sizes $big --warmup 5 \
      --steps 30 --csv "$OUT/bench_$tag.csv" 2>&1 | q | tee -a "$OUT/bench.log"; }
  two graph "100000 1000000" bench/bench_elastic.py
  two base "100000 1000000" $base/bench/bench_elastic.py
  two nograph "100000" bench/bench_elastic.py --no-graph
  two shuffled "1000000" bench/bench_elastic.py --shuffle
  two morton "1000000" bench/bench_elastic.py --shuffle --morton
  two skin "100000 1000000" bench/bench_elastic.py --skin 0.3
  left=$((${BUDGET:-540} - SECONDS)); [ $left -gt 60 ] && timeout $left python bench/bench_elastic.py --device cuda:0 \
    --plastic --sizes 4000000 --warmup 5 --steps 30 --csv "$OUT/bench_graph.csv" 2>&1 | q | tee -a "$OUT/bench.log"
  (cd "$OUT" && tar czf q.tgz $(ls ceilings.json graph_check.json bench.log bench_*.csv 2>/dev/null); rm -f ceilings.json \
    graph_check.json bench.log bench_*.csv) ;;
R)  # session 7: what the CPU cannot reach, most needed first: the total-Lagrangian Taylor bar at N = 16 and 12
    # (issue 9), the benchmark of Q once (issue 7), the hub at dx = 0.5 mm (issue 5), the necking bar at r0/32
    # (issue 3); resumable like P (call again on a warm machine with BUDGET = seconds)
  resumable
  for n in 16 12; do run1 taylor_ghost_tl_n$n python scenes/taylor_bar.py --device cuda:0 \
    --dx $(python -c "print(3.2e-3/$n)") --face ghost --reference-interval 0 --no-snapshots; done
  tail -n 2 $d/*.log > "$OUT/tails.txt"; (cd $d && tar czf "$OUT/runs.tgz" --exclude='checkpoint.npz' --exclude='*.png' *)
  [ -f q.done ] || { [ $(left) -gt 200 ] && BUDGET=$(( $(left) < 260 ? $(left) : 260 )) bash "$0" Q && touch q.done; }
  run1 hub_dx0.5_ghost python scenes/complex_die_forging.py --device cuda:0 --dx 5e-4 --time-scale 100 --ghost-dies --no-snapshots
  run1 necking_n32_ts10 python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/32)") --time-scale 10
  tail -n 2 $d/*.log > "$OUT/tails.txt"
  (cd $d && tar czf "$OUT/runs.tgz" --exclude='checkpoint.npz' --exclude='*.png' *) ;;
S)  # after session 7 (Taylor done, levers measured): the hub at dx = 0.5 mm to the full stroke (issue 5; ~80 000+
    # steps at ~9 ms, two or three calls on one warm machine), the necking bar at r0/32 (issue 3), then the Verlet
    # skin and 4e6 particles of the benchmark (issue 7). Resumable like P: call again with BUDGET = seconds.
  resumable
  [ -f $d/hubprof.done ] || { hub_profile 150 --cprofile; touch $d/hubprof.done; }
  run1 hub_dx0.5_ghost python scenes/complex_die_forging.py --device cuda:0 --dx 5e-4 --time-scale 100 --ghost-dies --no-snapshots
  run1 necking_n32_ts10 python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/32)") --time-scale 10
  if [ ! -f $d/skin.done ] && [ $(left) -gt 90 ]; then
    timeout $(( $(left) - 10 )) python bench/bench_elastic.py --device cuda:0 --plastic --sizes 100000 1000000 --warmup 10 \
      --steps 100 --skin 0.3 --csv "$OUT/bench_skin.csv" 2>&1 | q | tee -a "$OUT/bench.log" && touch $d/skin.done
  fi
  tail -n 2 $d/*.log > "$OUT/tails.txt"
  (cd $d && tar czf "$OUT/runs.tgz" --exclude='checkpoint.npz' --exclude='*.png' *) ;;
T)  # session 8: the hub's step profiled, then the hub at dx = 1 and 0.5 mm with the P-30 floor at 0.5 dx (dt never
    # below 0.3 (dx/2) / c_p: at most ~31 000 / ~61 000 steps for the stroke; the dx = 1 mm run against the CPU run
    # without the floor measures what the floor changes), then the plate at dx = 1 mm through its stroke (issue 7's
    # goal: under 10 minutes). Resumable like P: call again with BUDGET = seconds.
  resumable
  [ -f $d/hubprof.done ] || { hub_profile 150 --cprofile; touch $d/hubprof.done; }
  for dx in 5e-4 1e-3; do
    run1 hub_dx${dx}_floor0.5 python scenes/complex_die_forging.py --device cuda:0 --dx $dx --time-scale 100 --ghost-dies \
      --cfl-floor 0.5 --no-snapshots
  done
  run1 plate_dx1_mu0.1 python scenes/plate_forging.py --device cuda:0 --dx 1e-3 --time-scale 100 --mu 0.1
  tail -n 2 $d/*.log > "$OUT/tails.txt"
  (cd $d && tar czf "$OUT/runs.tgz" --exclude='checkpoint.npz' --exclude='*.png' *) ;;
W)  # session 9: what issues 5, 7 and 3 still lack, most needed first, resumable (BUDGET seconds a call): the hub at
    # dx = 0.5 mm with the P-30 floor through its stroke, the plate at dx = 1 mm through its stroke (timed), the
    # necking bar at r0/32, time scale 10 (history only)
  resumable
  # (its first call, session 9, also ran `validation/gpu_checks.py optimised --particles 100000` and the neighbour-records
  # benchmark of PERFORMANCE.md, commit dd7882c)
  run1 hub_dx5e-4_floor0.5 python scenes/complex_die_forging.py --device cuda:0 --dx 5e-4 --time-scale 100 --ghost-dies \
    --cfl-floor 0.5 --no-snapshots --history-every 50  # fewer rows: each one synchronises
  run1 plate_dx1_mu0.1 python scenes/plate_forging.py --device cuda:0 --dx 1e-3 --time-scale 100 --mu 0.1
  run1 necking_n32_ts10 python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/32)") --time-scale 10
  tail -n 3 $d/*.log > "$OUT/tails.txt"
  (cd $d && tar czf "$OUT/runs.tgz" --exclude='checkpoint.npz' --exclude='*.png' *) ;;
Z)  # session 10 -> 11, resumable (BUDGET seconds a call): issue 5's closing force with a tangent plane on each die
    # (commit c90baca; docs/VALIDATION.md §5): the hub at dx = 0.5 mm (65 088 particles, ~6.5 min of an H200) and
    # 0.625 mm (~4 min), all with the P-30 floor and their four snapshot .npz files (and their PNGs, matplotlib being
    # there); then the plate at dx = 1 mm through its stroke, the hub at 0.4 mm (~127 000 particles, ~16 min), the
    # necking bar at r0/32. One archive per run (at most eight files of 16 MiB).
  resumable
  # session 11: 1 mm ran on the CPU (two planes, full stroke), so the GPU runs 0.5 and 0.625 mm, the plate, then 0.4 mm
  hub2 5e-4; hub2 6.25e-4
  run1 plate_dx1_mu0.1 python scenes/plate_forging.py --device cuda:0 --dx 1e-3 --time-scale 100 --mu 0.1
  hub2 4e-4
  run1 necking_n32_ts10 python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/32)") --time-scale 10
  tail -n 3 $d/*.log > "$OUT/tails.txt"
  for r in $d/*/; do n=$(basename "$r")
    (cd $d && tar czf "$OUT/$n.tgz" --exclude='checkpoint.npz' --exclude='*.vtu' "$n" "$n.log"); done ;;
AB) # session 12 -> 13, resumable (BUDGET seconds a call): issue 5 was met (0.5 / 0.625 mm); issue 3 needs the neck
    # at a fine spacing and a slow pull (at time scale 1 r0/6 and r0/8 follow FE within ~2% to 6 mm on the CPU,
    # VALIDATION section 3): the necking bar at r0/16, time scale 3 with the P-30 floor (its check, ~3 min), then
    # time scale 1 (~840 000 steps without the floor, ~21 min), then r0/24 at time scale 3 (~48 000 particles,
    # ~15 min), then the hub at 0.4 mm (confirmation of issue 5). A run not finished when a call ends sends its
    # checkpoint and history back in 15 MiB parts ($OUT/ckpt_NAME.tgz.part-aa, -ab, ...); kept here under .gpu/ckpt/ (git-ignored) and carried up next session (carry [".gpu/ckpt"], 64 MiB at most:
    # r0/24 ~26 MB, r0/16 ~8 MB; the hub at 0.4 mm, ~70 MB, does not fit), the run resumes from it.
  resumable; restore_ckpt
  # at time scale 1 the P-30 step falls 25-fold by 6.7 mm (closest pairs in the neck; r0/6, CPU): the P-30 floor
  # at 0.5 dx first checked against the r0/16, time scale 3 run without it (0.390 at 7 mm, H100), then used
  necking 16 3 _floor0.5; necking 16 1 _floor0.5; necking 24 3 _floor0.5
  hub2 4e-4
  send_back ;;
AC) # session 13, resumable (BUDGET seconds a call): the resolution study of issue 3 at the slow pull, time scale 1
    # with the P-30 floor at 0.5 dx: r0/16 (~420 000 steps), r0/12, then r0/24 (~630 000 steps, carried to the next
    # session through .gpu/ckpt if unfinished). The floor's effect is measured on the CPU at r0/8, time scale 1,
    # against the run without it (docs/VALIDATION.md section 3).
  resumable; restore_ckpt
  for n in 16 12 24; do necking $n 1 _floor0.5; done
  send_back ;;
AD) # session 13 -> 14, resumable (BUDGET seconds a call): the neck's last millimetre concentrates in a slice of
    # material far thinner than r0/16 (docs/VALIDATION.md section 3), so the bar gets layers RATIO dx apart for
    # |z| < r0/2 (back to dx over the next r0; --midplane-refinement), time scale 3. Session 13 ran r0/16 at 0.5
    # (0.343 at 7 mm, H100, 427 s) and r0/12 at 0.5 to 2.4 mm (its checkpoint in .gpu/ckpt). Next: the family at
    # ratio 0.5 (r0/8, r0/12, r0/16: layers r0/16, r0/24, r0/32), then r0/16 at 0.25 (layers r0/64, ~550 000 steps),
    # then batch AC's r0/16 at time scale 1 with the P-30 floor
  resumable; restore_ckpt
  # session 14 order: the finest layers first (the 7 mm answer), then the ratio-0.5 family, then r0/8 at 0.25
  for spec in "16 0.25" "12 0.5" "8 0.5" "8 0.25"; do set -- $spec  # r0/16 at 0.5: done in session 13
    run1 necking_n$1_ts3_graded$2 python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/$1)") \
      --time-scale 3 --midplane-refinement $2 --refined-length 3.2065e-3 --refinement-ramp 6.413e-3
  done
  send_back ;;
AE) # session 14 -> 15, resumable (BUDGET seconds a call): session 14 measured r0/16 with layers r0/64 (ratio 0.25) at
    # time scale 3: 0.316 at 7 mm (+4.3%), the curve within 4.3%; 16 -> 32 -> 64 layers per r0 gave 0.390 -> 0.343 ->
    # 0.316 (docs/VALIDATION.md section 3). Next: r0/16 with layers r0/128 (ratio 0.125, ~875 000 steps: the 3% test),
    # then the ratio-0.125 family r0/8 (~440 000 steps), r0/12 (~660 000), then the ratio-0.25 family's r0/8 (resumed
    # from its checkpoint in .gpu/ckpt) and r0/12, then r0/16 at 0.25 and time scale 1 (~1.45 million steps)
    # First (session 14's prediction in docs/PERFORMANCE.md): threads per particle in the neighbour passes
    # (--neighbour-lanes) on the r0/16, ratio-0.25 bar, 1 to 32 lanes, and the identity check with the fastest;
    # the runs then use the fastest (one thread per particle, 1.70 ms a step in session 14, if none is faster).
  resumable; restore_ckpt
  if [ ! -f $d/lanes.txt ]; then
    for l in 1 2 4 8 16 32; do
      timeout 150 python bench/bench_scene.py necking_bar --device cuda:0 --dx $(python -c "print(6.413e-3/16)") \
        --time-scale 3 --midplane-refinement 0.25 --refined-length 3.2065e-3 --refinement-ramp 6.413e-3 \
        --neighbour-lanes $l --warmup 50 --steps 500 --json "$OUT/bench_necking_lanes$l.json" > $d/bench_lanes$l.log 2>&1
    done
    python -c "import json,glob; r={int(f.split('lanes')[-1][:-5]): json.load(open(f))['ms_per_step'] for f in
glob.glob('$OUT/bench_necking_lanes*.json')}; print(min(r, key=r.get) if r else 1)" > $d/lanes.txt
    timeout 120 python validation/gpu_checks.py optimised --device cuda:0 --particles 32768 --lanes $(cat $d/lanes.txt) \
      2>&1 | q | tee "$OUT/identity_lanes.json"
  fi
  lanes=$(cat $d/lanes.txt)
  for spec in "16 0.125 3" "8 0.125 3" "12 0.125 3" "8 0.25 3" "12 0.25 3" "16 0.25 1"; do set -- $spec
    run1 necking_n$1_ts$3_graded$2 python scenes/necking_bar.py --device cuda:0 --dx $(python -c "print(6.413e-3/$1)") \
      --time-scale $3 --midplane-refinement $2 --refined-length 3.2065e-3 --refinement-ramp 6.413e-3 --neighbour-lanes $lanes
  done
  send_back ;;
AG) # session 17, resumable (BUDGET seconds a call): issue 3's last point, the family of r0/16 at ratio 0.125.
    # r0/12 (~640 000 steps, ~880 s on an H100; ~42 h of one CPU core, 236 ms a step), which runs on the session's CPU
    # meanwhile: its checkpoint is taken from .gpu/ckpt (packed fresh for every call), or else validation/checkpoints,
    # only when the GPU starts it, so that the GPU goes on from where the CPU got to. (r0/8 was in this batch too
    # until session 19 finished it on the CPU.)
  resumable
  # the run's checkpoint, if one was carried up, is taken when the GPU first reaches the run (marker $d/NAME.gpu)
  fresh() { local n=necking_n$1_ts3_graded0.125; [ -f $d/$n.gpu ] && return; [ $(left) -gt 60 ] || return 1
    rm -rf $d/$n; restore_ckpt; touch $d/$n.gpu; }
  fresh 12 && necking_af 12 0.125 3
  # (session 19: r0/8 finished on the CPU, 428 540 steps, 32 456 s; docs/necking/history_cpu_n8_ts3_graded0.125.csv)
  send_back ;;
AH) # session 27, resumable (BUDGET seconds a call): session 27's H100 finished AG's r0/12 from the CPU's step 314 896,
    # which completed the ratio-0.125 family (r0/8 on the CPU, r0/12 on the CPU then the GPU, r0/16 on the GPU). Here the
    # two coarser members again from step 0 on the GPU alone: their run times on the GPU (issue 3 asks for them), and the
    # CPU-vs-GPU agreement of whole runs (a run is deterministic on one device, not across devices)
  resumable
  necking_af 12 0.125 3 _gpu; necking_af 8 0.125 3 _gpu
  send_back ;;
AI) # session 27, one call (BUDGET seconds): r0/16 at ratio 0.125 from step 0 with today's code, as far as the budget
    # goes, against session 15's history of the same run (docs/necking/history_h100_n16_ts3_graded0.125.csv)
  resumable
  necking_af 16 0.125 3 _gpu27
  send_back; rm -f "$OUT"/ckpt_*.part-* ;;
AF) # session 15 -> 16, resumable (BUDGET seconds a call): session 15 measured r0/16 with layers r0/128 (ratio 0.125) at
    # time scale 3: 0.304 at 7 mm (+0.5%), the curve within 0.49% (docs/VALIDATION.md section 3); 4 lanes were the
    # fastest (docs/PERFORMANCE.md session 15). Left for issue 3: the family of that run, r0/8 and r0/12 at ratio 0.125
    # (r0/8 started on the CPU in session 15; that checkpoint, git-ignored, did not reach session 16's machine; started
    # again on the CPU in session 16, its checkpoint committed in validation/checkpoints), then the ratio-0.25
    # family's r0/8 (its session-14 checkpoint lost the same way: from step 0) and r0/12, then r0/16 at 0.25 and
    # time scale 1 (the speed at a fine spacing). After the family: the cost of a history row and of a snapshot on the GPU (bench_scene, r0/8 at 0.125) and the one-lane step
    # of the folded kernels (r0/16 at 0.25, against session 15's 1.295 ms); the runs write a row every 50 steps
    # (--history-every 50; was 10). One process at a time: side by side they only time-slice the GPU (batch O,
    # session 5: each ~10x slower)
  resumable; restore_ckpt
  # the acceptance first: r0/8 from the checkpoint of its CPU start (session 16; a run finished where a short call
  # could finish only one), then r0/12
  necking_af 8 0.125 3; necking_af 12 0.125 3
  [ -f $d/bench_row.done ] || [ $(left) -lt 150 ] || {
    timeout 60 python bench/bench_scene.py necking_bar --device cuda:0 --dx $(python -c "print(6.413e-3/8)") \
      --time-scale 3 --midplane-refinement 0.125 --refined-length 3.2065e-3 --refinement-ramp 6.413e-3 \
      --neighbour-lanes 4 --warmup 50 --steps 300 --json "$OUT/bench_row_n8.json" > $d/bench_row.log 2>&1
    # session 15's folded kernels at one lane against its benchmark of the kernels before: 1.295 ms (H100)
    timeout 60 python bench/bench_scene.py necking_bar --device cuda:0 --dx $(python -c "print(6.413e-3/16)") \
      --time-scale 3 --midplane-refinement 0.25 --refined-length 3.2065e-3 --refinement-ramp 6.413e-3 \
      --neighbour-lanes 1 --warmup 50 --steps 500 --json "$OUT/bench_necking_lanes1.json" >> $d/bench_row.log 2>&1
    touch $d/bench_row.done; }
  necking_af 8 0.25 3; necking_af 12 0.25 3; necking_af 16 0.25 1
  send_back ;;
Y)  # session 10: a block of lanes per particle in the neighbour passes (prediction in PERFORMANCE.md) on the 1e6
    # block, the identity check with lanes, then batch W (hub dx 0.5 mm, plate dx 1 mm, necking r0/32) with the
    # faster setting (LANES) for the rest of BUDGET. Ran with commit 92bd82f (the lever, measured 1.7x slower and
    # reverted: `git cherry-pick -n 92bd82f` to run it again; W no longer takes LANES)
  timeout 110 python bench/bench_elastic.py --device cuda:0 --plastic --sizes 1000000 --morton --skin 0.3 --warmup 10 \
    --steps 30 --lanes 1 32 --csv "$OUT/bench_y.csv" 2>&1 | q | tee -a "$OUT/bench_y.log"
  timeout 60 python validation/gpu_checks.py optimised --device cuda:0 --particles 100000 --lanes 32 2>&1 | q \
    | tee "$OUT/gpu_check_lanes32.json"
  LANES=$(python -c "import csv,sys; r=list(csv.DictReader(open(sys.argv[1]))); b=min(r, key=lambda x: float(x['ms_per_step']))
print(b['order'].split('lanes')[1] if 'lanes' in b['order'] else 1)" "$OUT/bench_y.csv" 2>/dev/null || echo 1)
  echo "lanes for the scenes: $LANES" | tee "$OUT/lanes.txt"
  LANES=$LANES BUDGET=$((${BUDGET:-540} - SECONDS)) bash "$0" W ;;
X)  # session 9, a short call (first `git cherry-pick -n 5268ed6 && git checkout HEAD -- docs bench`: the lever was
    # reverted unmeasured): the flux pass with the reflected tensors applied to vectors (image_tensor_times) against
    # the code before (carried as .gpu/base/base.tgz, the same card, the same call), 1e6 block, Z-order, skin 0.3 dx;
    # then the block at 1e5 and 4e6 particles, then the hub at dx = 0.5 mm for what is left
  base=/tmp/wsph/base; rm -rf $base; mkdir -p $base; [ -f .gpu/base/base.tgz ] && tar xzf .gpu/base/base.tgz -C $base
  for b in $base/bench/bench_elastic.py bench/bench_elastic.py; do
    timeout 80 python $b --device cuda:0 --plastic --sizes 1000000 --morton --skin 0.3 --warmup 10 --steps 30 \
      --csv "$OUT/bench_x.csv" 2>&1 | q | tee -a "$OUT/bench_x.log"; done
  timeout 120 python bench/bench_elastic.py --device cuda:0 --plastic --sizes 100000 4000000 --morton --skin 0.3 \
    --warmup 10 --steps 30 --csv "$OUT/bench_x.csv" 2>&1 | q | tee -a "$OUT/bench_x.log"
  left=$((${BUDGET:-300} - SECONDS)); [ $left -gt 30 ] && timeout $left python scenes/complex_die_forging.py \
    --device cuda:0 --dx 5e-4 --time-scale 100 --ghost-dies --cfl-floor 0.5 --no-snapshots --frames 0 --quiet \
    --history-every 50 --out "$OUT/hub_dx0.5" > "$OUT/hub.log" 2>&1
  rm -f "$OUT"/*/checkpoint.npz ;;
U)  # session 8, a short call: the die scenes' step profiled (hub dx 0.5 mm, plate dx 1 mm), the Verlet skin on the
    # benchmark block, then the plate at dx = 1 mm for what is left (ms/step over its first part of the stroke)
  hub_profile 150 --cprofile
  timeout 100 python bench/bench_scene.py plate_forging --device cuda:0 --dx 1e-3 --time-scale 100 --cprofile \
    --json "$OUT/bench_plate_dx1.json" >> "$OUT/bench_hub.log" 2>&1
  timeout 120 python bench/bench_elastic.py --device cuda:0 --plastic --sizes 100000 1000000 --warmup 10 --steps 100 \
    --skin 0.3 --morton --csv "$OUT/bench_skin.csv" 2>&1 | q | tee -a "$OUT/bench.log"
  timeout 60 python bench/bench_elastic.py --device cuda:0 --plastic --sizes 1000000 --warmup 10 --steps 100 \
    --morton --csv "$OUT/bench_skin.csv" 2>&1 | q | tee -a "$OUT/bench.log"
  resort_bench "$OUT/bench_skin.csv"
  left=$((${BUDGET:-540} - SECONDS)); [ $left -gt 30 ] && timeout $left python scenes/plate_forging.py --device cuda:0 \
    --dx 1e-3 --time-scale 100 --mu 0.1 --frames 0 --quiet --out "$OUT/plate_dx1" > "$OUT/plate.log" 2>&1
  rm -f "$OUT"/*/checkpoint.npz "$OUT"/*/*.png ;;
V)  # session 8, the last ~4 minutes: periodic re-sorting of a shuffled 1e6 block, the Verlet skin, the hub's profile
  resort_bench "$OUT/bench_v.csv"
  timeout 50 python bench/bench_elastic.py --device cuda:0 --plastic --sizes 1000000 --morton --skin 0.3 --warmup 10 \
    --steps 30 --csv "$OUT/bench_v.csv" 2>&1 | q | tee -a "$OUT/bench.log"
  hub_profile 80 ;;
H)  # a short call: the Taylor bar x3, then the ghost-die plate (frictionless, dx = 2 mm, time scale 100)
  bash "$0" E
  left=$((175 - SECONDS)); [ $left -gt 20 ] && timeout $left python scenes/plate_forging.py --device cuda:0 --dx 2e-3 \
    --time-scale 100 --mu 0 --ghost-dies --frames 0 --quiet --out "$OUT/plate_dx2_ghost_mu0" 2>&1 | q | tee -a "$OUT/plate.log"
  rm -f "$OUT"/*/checkpoint.npz ;;
esac
