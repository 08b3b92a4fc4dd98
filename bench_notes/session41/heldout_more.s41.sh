#!/bin/bash
# session 41: heldout_dyn.s41.sh's pair at another training seed (argument: 101 or 102), same code
# snapshot /tmp/snaps/s41m, one core
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s41m
cd /work/cells
s=$1
for nd in 2 20; do
  $P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 1 --first-seed $s \
     --set eval_episodes=1,n_dyn=$nd --out s41_heldout_ndyn${nd}_s$s > s41_heldout_ndyn${nd}_s$s.log 2>&1
done
