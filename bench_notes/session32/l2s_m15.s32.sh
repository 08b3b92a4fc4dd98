#!/bin/bash
# session 32: the l2-mpc-s M1.5 F1 B1 cheetah table cell (configs/cheetah.json: 0.3 anchor at M1.5)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s32
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos l2-mpc-s --variants "M1.5 F1 B1" --seeds 3 --out ch32_l2s_m15 > ch32_l2s_m15.log 2>&1
