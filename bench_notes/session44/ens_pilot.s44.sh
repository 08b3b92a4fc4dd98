#!/bin/bash
# session 44: a closed-loop pilot of dyn_ensemble=5, matched to fitdata.s44.sh (the same command, key
# and body, only the ensemble differs): L2-MPC-S, torso x2 with a broken back ankle, training seed
# 100, 12 iterations, no evaluation; compares the runs' own per-iteration dyn_heldout_h and training
# returns. One seed: a pilot, not the test (its rule: BENCHMARKS.md, session 44). Code of cf7ac6c
# from a snapshot (/tmp/snaps/s44b), this CPU, one core.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s44b
cd /work/cells
F=s44_fitdata_ens5
$P -m ganmpc_jax.cli train --task cheetah --algo l2-mpc-s --torso-mass 2 --broken-ankle back --seed 100 \
   --n-mpc 12 --no-eval --dyn-ensemble 5 --out $F > $F.log 2>&1
