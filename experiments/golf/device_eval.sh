#!/usr/bin/env bash
# `golf` evaluations on the CPU cores of a machine without casadi (a lent accelerator's host, say): the cache
# ($MJGOLF_CACHE) must already hold the preset's swing model, fitted on a machine with casadi by any `golf` run
# (`python -m mjgolf.eval --preset golf --method best --n 1`). Each argument "NAME:ARGS" is one
# `python -m mjgolf.eval --preset golf ARGS` into $OUT/NAME; a run left unfinished by an earlier call and carried
# back under $FROM/NAME is completed (--resume). Runs start while $DEADLINE seconds are not spent.
# Usage: OUT=dir DEADLINE=540 bash experiments/golf/device_eval.sh "best-s0:--method best --n 100 --seed 0"
set -uo pipefail
OUT=${OUT:-runs/device}
FROM=${FROM:-.devruns}
JOBS=${JOBS:-$(nproc)}
END=$(($(date +%s) + ${DEADLINE:-540}))
export PYTHONPATH=$PWD${PYTHONPATH:+:$PYTHONPATH} PYTHONUNBUFFERED=1 OMP_NUM_THREADS=1
mkdir -p "$OUT"
nproc
for spec in "$@"; do
  name=${spec%%:*}
  args=${spec#*:}
  left=$((END - $(date +%s)))
  if [ "$left" -lt 30 ]; then
    echo "device_eval: no time left for $name"
    continue
  fi
  resume=""
  if [ -d "$FROM/$name" ]; then
    cp -r "$FROM/$name" "$OUT/$name"
    resume="--resume"
  fi
  # shellcheck disable=SC2086  # ARGS are the eval's own words
  timeout "$left" python -m mjgolf.eval --preset golf $args --jobs "$JOBS" --out "$OUT/$name" $resume 2>&1 |
    tr '\r' '\n' | grep -v "it/s\]$" | tail -n 25
done
