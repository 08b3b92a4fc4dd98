#!/bin/bash
# session 30: the L2-MPC-S M1.25 F1 B1 table cell, same anchor (the row's comparison)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s30
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos l2-mpc-s --variants "M1.25 F1 B1" --seeds 3 --out ch_m125_l2s > ch_m125_l2s.log 2>&1
