#!/bin/bash
# session 35: the cost weight with a rate of its own, pendulum P3, GAN-MPC, training seeds 100-101,
# alpha_lr_scale 1 (today's default) against 100 in one vmapped sweep; 8 evaluation episodes a run.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s35b
cd /work/cells
$P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 2 --first-seed 100 \
   --alpha-lr-scale 1,100 --set eval_episodes=8 --out s35_alpha_p3 > s35_alpha_p3.log 2>&1
