#!/bin/bash
while kill -0 2094 2>/dev/null; do sleep 10; done
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s29
cd /work/cells
$P -m ganmpc_jax.cli eval /work/cells/ch_l2s/runs/cheetah/M1_F1_B1_l2-mpc-s_af96ee3ead/seed2 > ch_l2s_seed2.log 2>&1
