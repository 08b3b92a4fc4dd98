#!/bin/bash
# session 35: the gan-mpc M1 F0 B1 cheetah table cell (broken front ankle, revision 2: spring removed, motor kept)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s35
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc --variants "M1 F0 B1" --seeds 3 --out ch35_gan_f0 > ch35_gan_f0.log 2>&1
