#!/bin/bash
# session 41: what n_dyn 20 changes in the model, read from the new held-out dynamics metrics
# (dyn_heldout, dyn_heldout_h): pendulum P3, GAN-MPC, training seed 100, n_dyn 2 then 20, one
# evaluation episode (the learning curves are the point). Code snapshot /tmp/snaps/s41m: 965ee53 but
# for reproduce.py's progress line, which does not yet show dyn_heldout_h (the metrics are the same).
# Waits for the given processes first.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s41m
cd /work/cells
for pid in "$@"; do while kill -0 $pid 2>/dev/null; do sleep 20; done; done
for nd in 2 20; do
  $P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 1 --first-seed 100 \
     --set eval_episodes=1,n_dyn=$nd --out s41_heldout_ndyn${nd} > s41_heldout_ndyn${nd}.log 2>&1
done
