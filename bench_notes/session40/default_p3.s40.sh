#!/bin/bash
# session 40: the arm gen100_p3.s40.sh is compared with: pendulum P3, GAN-MPC, training seeds
# 100-101, the default gen_steps 10, 8 evaluation episodes a run, same code snapshot.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s40
cd /work/cells
$P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 2 --first-seed 100 \
   --set eval_episodes=8 --out s40_gen10_p3 > s40_gen10_p3.log 2>&1
