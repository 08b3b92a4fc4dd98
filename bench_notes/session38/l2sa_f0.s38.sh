#!/bin/bash
# session 38 (rerun of session 37's, lost to a restart): the l2-mpc-sa M1 F0 B1 cheetah table cell (broken front ankle), this CPU, one core
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s38
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos l2-mpc-sa --variants "M1 F0 B1" --seeds 3 --out ch38_l2sa_f0 > ch38_l2sa_f0.log 2>&1
