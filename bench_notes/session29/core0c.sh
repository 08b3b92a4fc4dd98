#!/bin/bash
# after the L2-MPC-S cell's seed 2 is evaluated (core0b.sh): section 4's 0.3 arm
while kill -0 6774 2>/dev/null; do sleep 10; done
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s29b
cd /work/cells
$P -m ganmpc_jax.cli sweep --task cheetah --algo gan-mpc --torso-mass 1.25 --seeds 3 --first-seed 100 --action-weight 0.3 --set eval_episodes=8 --out m125_aw03 > m125_aw03.log 2>&1
