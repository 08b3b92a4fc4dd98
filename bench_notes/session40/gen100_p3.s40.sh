#!/bin/bash
# session 40: the generator's step budget, pendulum P3, GAN-MPC, training seeds 100-101:
# gen_steps 100 (ten times the default 10); 8 evaluation episodes a run. The default arm is
# default_p3.s40.sh (same code snapshot, same seeds, run beside it on the other core).
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s40
cd /work/cells
$P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 2 --first-seed 100 \
   --set eval_episodes=8,gen_steps=100 --out s40_gen100_p3 > s40_gen100_p3.log 2>&1
