#!/bin/bash
# session 35: the cost weight with a rate of its own where the learned term has room (Polyak 0),
# pendulum P3, GAN-MPC, training seeds 100-101, alpha_lr_scale 1 against 10 (Polyak 0 takes the whole
# step, so 10 gives the logit the ~0.1 per iteration that 100 gives it under Polyak 0.9).
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s35b
cd /work/cells
$P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 2 --first-seed 100 \
   --polyak 0 --alpha-lr-scale 1,10 --set eval_episodes=8 --out s35_alpha_p3_polyak0 > s35_alpha_p3_polyak0.log 2>&1
