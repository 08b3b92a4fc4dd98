#!/bin/bash
# session 39: the l2-mpc-s M1 F0 B1 cheetah table cell (broken front ankle), this CPU, one core
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s39
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos l2-mpc-s --variants "M1 F0 B1" --seeds 3 --out ch39_l2s_f0 > ch39_l2s_f0.log 2>&1
