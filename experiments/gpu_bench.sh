#!/usr/bin/env bash
# The GPU numbers of the README: MJX strike throughput (batch sweep), a 6.5k and a 1M-strike
# `python -m mjgolf.collect --backend mjx`, and the MJX-vs-C agreement (float32 and float64).
# Run from the repo root on a machine with jax[cuda], mujoco and mujoco-mjx (no casadi or mink needed
# when $MJGOLF_CACHE already holds a fresh standoff.json and sampler.json: prepare them on the CPU with
# `MJGOLF_CACHE=DIR python experiments/gpu_cache.py --prepare`; the run stops first if they are stale).
# Usage: OUT=dir bash experiments/gpu_bench.sh
set -uo pipefail
OUT=${OUT:-runs/gpu}
mkdir -p "$OUT"
export PYTHONPATH=$PWD${PYTHONPATH:+:$PYTHONPATH} PYTHONUNBUFFERED=1
python experiments/gpu_cache.py || exit 1
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv | tee "$OUT/gpu.txt"
python experiments/bench_collect.py --no-mjx-cpu --batches "${BATCHES:-1024,4096,16384,65536}" 2>&1 | tee "$OUT/bench_collect.md"
for n in 6500 1000000; do
  python -m mjgolf.collect --n $n --backend mjx --no-fit --out /tmp/collect_$n 2>&1 | tail -4 | tee "$OUT/collect_$n.log"
  python -c "import json, sys; m = json.load(open(sys.argv[1])); m.pop('config'); m.pop('sampler'); json.dump(m, open(sys.argv[2], 'w'), indent=1)" \
    /tmp/collect_$n/meta.json "$OUT/collect_${n}_meta.json"
done
python experiments/mjx_agreement.py --n 512 ${AGREE_ARGS---x64} 2>&1 | tail -20 | tee "$OUT/mjx_agreement.md"
