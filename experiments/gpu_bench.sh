#!/usr/bin/env bash
# The GPU numbers of the README: MJX strike throughput, 6.5k and 1M-strike collections, MJX-vs-C agreement.
# Run from the repo root on a machine with jax[cuda], mujoco and mujoco-mjx (no casadi needed when
# $MJGOLF_CACHE already holds standoff.json and sampler.json from `python -m mjgolf.collect`).
# Usage: OUT=dir bash experiments/gpu_bench.sh
set -uo pipefail
OUT=${OUT:-runs/gpu}
mkdir -p "$OUT"
export PYTHONPATH=$PWD PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv | tee "$OUT/gpu.txt"
python experiments/bench_collect.py --no-mjx-cpu --batches 1024,4096,8192,16384,32768,65536 2>&1 | tee "$OUT/bench_collect.md"
for n in 6500 1000000; do
  python -m mjgolf.collect --n $n --backend mjx --no-fit --out /tmp/collect_$n 2>&1 | tail -4 | tee "$OUT/collect_$n.log"
  cp /tmp/collect_$n/meta.json "$OUT/collect_${n}_meta.json"
done
python experiments/mjx_agreement.py --n 512 2>&1 | tail -20 | tee "$OUT/mjx_agreement.md"
