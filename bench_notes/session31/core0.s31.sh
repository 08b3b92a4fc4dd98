#!/bin/bash
# session 31: the L2-MPC-SA M1 F1 B1 table cell (the demonstrator's body, anchor 300 from configs/cheetah.json)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s31
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos l2-mpc-sa --variants "M1 F1 B1" --seeds 3 --out ch_l2sa > ch_l2sa.log 2>&1
