#!/bin/bash
# session 30: the GAN-MPC M1.25 F1 B1 table cell with the anchor session 29's rule chose (300)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s30
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc --variants "M1.25 F1 B1" --seeds 3 --out ch_m125 > ch_m125.log 2>&1
