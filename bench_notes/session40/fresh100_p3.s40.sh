#!/bin/bash
# session 40: gen_steps 100 with a fresh batch of demonstrator windows for each generator step
# (gen_windows=fresh, f1e88c5), pendulum P3, GAN-MPC, training seeds 100-101, 8 evaluation episodes a
# run; compared with default_p3.s40.sh and gen100_p3.s40.sh (same seeds, one core each).
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s40b
cd /work/cells
$P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 2 --first-seed 100 \
   --set eval_episodes=8,gen_steps=100,gen_windows=fresh --out s40_fresh100_p3 > s40_fresh100_p3.log 2>&1
