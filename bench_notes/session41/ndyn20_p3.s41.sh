#!/bin/bash
# session 41: pendulum P3, GAN-MPC, n_dyn 20 (the paper's 2 is pendulum's default), training seeds
# 100-102, 8 evaluation episodes in the sweep (key 1000000 + seed) and 16 more (key 2000000 + seed),
# as session 40's default arm s40_gen10_p3* (compared by compare_ndyn.py)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s41
cd /work/cells
$P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 2 --first-seed 100 \
   --set eval_episodes=8,n_dyn=20 --out s41_ndyn20_p3 > s41_ndyn20_p3.log 2>&1
$P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 1 --first-seed 102 \
   --set eval_episodes=8,n_dyn=20 --out s41_ndyn20_p3_s102 > s41_ndyn20_p3_s102.log 2>&1
for run in s41_ndyn20_p3/pole_mass3_s100 s41_ndyn20_p3/pole_mass3_s101 s41_ndyn20_p3_s102/pole_mass3_s102; do
  s=${run: -3}
  $P -m ganmpc_jax.cli eval $run --episodes 16 --seed $((2000000 + s)) > ${run//\//_}_more.log 2>&1
done
