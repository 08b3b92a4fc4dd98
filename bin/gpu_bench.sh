#!/usr/bin/env bash
# The GPU measurements of the real-time MPC issue in one call: iLQR at batch 1..4096 for the pendulum and
# cheetah shapes (with and without --unroll), then the paper pendulum run end to end.
# Usage (device machine, after the install line of ../shared/gpu/prepare.sh, from /tmp):
#   OUT=dir ROOT=checkout bash $ROOT/bin/gpu_bench.sh
set -u
OUT=${OUT:?set OUT}; ROOT=${ROOT:?set ROOT}
export PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,driver_version --format=csv > "$OUT/gpu.txt" 2>&1
for prob in pendulum cheetah; do
  for unroll in 1 10; do
    timeout 120 python3 "$ROOT/bin/bench_ilqr.py" --problem $prob --batches 1,64,1024,4096 --repeats 5 \
      --unroll $unroll > "$OUT/ilqr_${prob}_unroll$unroll.md" 2>&1
  done
done
timeout ${TRAIN_S:-300} python3 "$ROOT/bin/bench_train.py" --task pendulum --json "$OUT/train.json" > "$OUT/train.log" 2>&1
echo "train exit $?" >> "$OUT/train.log"
