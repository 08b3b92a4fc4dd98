#!/bin/bash
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s29
cd /work/cells
$P -m ganmpc_jax.cli reproduce --table cheetah --algos l2-mpc-s --variants "M1 F1 B1" --seeds 3 --out ch_l2s > ch_l2s.log 2>&1
$P -m ganmpc_jax.cli sweep --task cheetah --algo gan-mpc --torso-mass 1.25 --seeds 3 --first-seed 100 --action-weight 300 --set eval_episodes=8 --out m125_aw300 > m125_aw300.log 2>&1
