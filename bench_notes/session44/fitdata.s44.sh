#!/bin/bash
# session 44: imitator episodes for the offline dynamics-fit probe (bin/dyn_fit_probe.py): L2-MPC-S
# (the fit is the same in every MPC algorithm), torso x2 with a broken back ankle, training seed 100
# (a tuning seed), 12 iterations, no evaluation; its last checkpoint's replay set holds the 12
# episodes. This CPU, one core.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s44
cd /work/cells
F=s44_fitdata
$P -m ganmpc_jax.cli train --task cheetah --algo l2-mpc-s --torso-mass 2 --broken-ankle back --seed 100 \
   --n-mpc 12 --no-eval --out $F > $F.log 2>&1
