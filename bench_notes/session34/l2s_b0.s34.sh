#!/bin/bash
# session 34: the l2-mpc-s M1 F1 B0 cheetah table cell (broken back ankle, revision 2), beside gan-mpc's
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s34b
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos l2-mpc-s --variants "M1 F1 B0" --seeds 3 --out ch34_l2s_b0 > ch34_l2s_b0.log 2>&1
