#!/bin/bash
# after the L2-MPC-S cell's seed 1 is evaluated: stop its reproduce (seed 2 is evaluated on core 0), then section 4's 300 arm
until grep -q "seed(s) 1 evaluated in" /work/cells/ch_l2s.log; do sleep 10; done
kill 2093
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s29b
cd /work/cells
$P -m ganmpc_jax.cli sweep --task cheetah --algo gan-mpc --torso-mass 1.25 --seeds 3 --first-seed 100 --action-weight 300 --set eval_episodes=8 --out m125_aw300 > m125_aw300.log 2>&1
