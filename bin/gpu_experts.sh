#!/usr/bin/env bash
# Trains the three demonstrators side by side on one GPU and records 50 demonstrations each.
# Usage (device machine, after the install line of ../shared/gpu/prepare.sh): OUT=dir bash bin/gpu_experts.sh
set -u
OUT=${OUT:?set OUT}
mkdir -p "$OUT/work"
export XLA_PYTHON_CLIENT_MEM_FRACTION=0.3 PYTHONUNBUFFERED=1
for t in ${TASKS:-cartpole pendulum cheetah}; do
  (
    timeout "${LIMIT_S:-520}" python3 -m ganmpc_jax.cli expert --task "$t" --out "$OUT/work/expert_$t" \
      && python3 -m ganmpc_jax.cli demos --task "$t" --expert "$OUT/work/expert_$t" --episodes 50 \
           --out "$OUT/work/demos_$t/$t.npz"
    echo "exit $?"
    tar -C "$OUT/work" -cf "$OUT/$t.tar" "expert_$t" "demos_$t" 2>/dev/null
  ) > "$OUT/$t.log" 2>&1 &
done
wait
rm -rf "$OUT/work"
nvidia-smi --query-gpu=name,driver_version --format=csv > "$OUT/gpu.txt" 2>&1
