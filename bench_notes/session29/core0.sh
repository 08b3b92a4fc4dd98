#!/bin/bash
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s29
cd /work/cells
$P -m ganmpc_jax.cli sweep --task cheetah --algo l2-mpc-s --torso-mass 2 --seeds 3 --first-seed 100 --set eval_episodes=8 --out m2_l2s > m2_l2s.log 2>&1
$P -m ganmpc_jax.cli sweep --task cheetah --algo gan-mpc --torso-mass 1.25 --seeds 3 --first-seed 100 --action-weight 0.3 --set eval_episodes=8 --out m125_aw03 > m125_aw03.log 2>&1
