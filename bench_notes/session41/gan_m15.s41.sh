#!/bin/bash
# session 41: the gan-mpc cheetah cells M1.5 F0 B1 then M1.5 F1 B0 (torso x1.5 with a broken front,
# then back, ankle; each row's first MPC cell), this CPU, one core, paper settings
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s41
cd /work/cells
for V in "M1.5 F0 B1" "M1.5 F1 B0"; do
  F=ch41_gan_$(echo "$V" | tr -d ' .')
  $P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc --variants "$V" --seeds 3 --out $F > $F.log 2>&1
done
