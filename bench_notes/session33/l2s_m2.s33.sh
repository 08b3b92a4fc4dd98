#!/bin/bash
# session 33: the l2-mpc-s M2 F1 B1 cheetah table cell (configs/cheetah.json anchors as fixed)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s33
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos l2-mpc-s --variants "M2 F1 B1" --seeds 3 --out ch33_l2s_m2 > ch33_l2s_m2.log 2>&1
