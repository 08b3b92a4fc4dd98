#!/bin/bash
# session 40: the gan-mpc M1.25 F1 B0 cheetah table cell (torso x1.25, broken back ankle; the row's
# first MPC cell), this CPU, one core
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s40
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc --variants "M1.25 F1 B0" --seeds 3 --out ch40_gan_m125b0 > ch40_gan_m125b0.log 2>&1
