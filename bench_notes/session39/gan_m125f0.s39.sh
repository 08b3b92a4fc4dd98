#!/bin/bash
# session 39: the gan-mpc M1.25 F0 B1 cheetah table cell (torso x1.25, broken front ankle), this CPU, one core
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s39
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc --variants "M1.25 F0 B1" --seeds 3 --out ch39_gan_m125f0 > ch39_gan_m125f0.log 2>&1
