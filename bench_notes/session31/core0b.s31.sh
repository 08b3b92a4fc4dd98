#!/bin/bash
# session 31: after the L2-MPC-SA cell, the partially observed GAN-MPC M1 F1 B1 table cell (anchor 300, configs/cheetah.json)
while pgrep -f "out ch_l2sa" > /dev/null; do sleep 20; done
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s31
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc-partial --variants "M1 F1 B1" --seeds 3 --out ch_partial > ch_partial.log 2>&1
