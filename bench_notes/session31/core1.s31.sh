#!/bin/bash
# session 31: the GAN-MPC M1.5 F1 B1 table cell (configs/cheetah.json: no by_physics entry, the 0.3 default anchor)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s31
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc --variants "M1.5 F1 B1" --seeds 3 --out ch_m15 > ch_m15.log 2>&1
