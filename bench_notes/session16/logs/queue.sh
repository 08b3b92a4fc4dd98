#!/usr/bin/env bash
# queue.sh CORE WAITLOG KILLPAT  CELL:SEED ...   -- waits for "trained in" in WAITLOG, kills the reproduce
# matching KILLPAT, then evaluates each CELL's seed in turn on CORE (one process each).
core=$1; waitlog=$2; killpat=$3; shift 3
until grep -q "trained in" "$waitlog"; do sleep 20; done
pkill -f "$killpat" ; sleep 5
for job in "$@"; do
  cell=${job%%:*}; k=${job##*:}
  dir=$(ls -d /tmp/s16/cells/$cell/runs/pendulum/*_gan-mpc_*/seed$k)
  echo "$(date -u +%T) start $cell seed$k $dir"
  (cd /tmp && PYTHONPATH=/tmp/snaps/s16 taskset -c $core /work/main/.venv/bin/python -m ganmpc_jax.cli eval "$dir" --seed $((1000000 + k))) > /tmp/s16/evals/${cell}_seed$k.log 2>&1
  echo "$(date -u +%T) done $cell seed$k rc=$?"
done
