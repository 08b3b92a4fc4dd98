#!/bin/bash
# session 33: the BC cells of the six broken-ankle cheetah rows, the ankle now losing its spring only (the physics_revision commit)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s33c
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos bc --variants "M1 F0 B1,M1 F1 B0,M1.25 F0 B1,M1.25 F1 B0,M1.5 F0 B1,M1.5 F1 B0,M2 F0 B1,M2 F1 B0" --seeds 3 --out ch33_bc_ankle > ch33_bc_ankle.log 2>&1
