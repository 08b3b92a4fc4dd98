#!/bin/bash
# session 33 probe: BC at two broken-ankle rows with the ankle's spring removed but its motor kept
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s33spring
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos bc --variants "M1 F0 B1,M1 F1 B0" --seeds 3 --out ch33_bc_spring > ch33_bc_spring.log 2>&1
