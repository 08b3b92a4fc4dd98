#!/bin/bash
# session 34: the gan-mpc M1 F1 B0 cheetah table cell (broken back ankle, revision 2: spring removed, motor kept)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s34
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc --variants "M1 F1 B0" --seeds 3 --out ch34_gan_b0 > ch34_gan_b0.log 2>&1
