#!/bin/bash
# session 42: after gan_m2.s42.sh (M2 F1 B0), the gan-mpc cheetah cell M2 F0 B1 (torso x2, broken
# front ankle; the row's first MPC cell), this CPU, one core, paper settings.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s42
cd /work/cells
while pgrep -f "gan_m2.s42.sh" > /dev/null; do sleep 20; done
V="M2 F0 B1"; F=ch42_gan_M2F0B1
$P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc --variants "$V" --seeds 3 --out $F > $F.log 2>&1
