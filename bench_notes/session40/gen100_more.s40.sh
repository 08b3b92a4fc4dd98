#!/bin/bash
# session 40, the step budget's follow-up (rule in README.md, written before it ran): training seed
# 102 for both arms (8 episodes, as 100-101), then 16 new episodes (key 2000000 + seed) for all six runs.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s40
cd /work/cells
$P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 1 --first-seed 102 \
   --set eval_episodes=8,gen_steps=100 --out s40_gen100_p3_s102 > s40_gen100_p3_s102.log 2>&1
$P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 1 --first-seed 102 \
   --set eval_episodes=8 --out s40_gen10_p3_s102 > s40_gen10_p3_s102.log 2>&1
for arm in gen10 gen100; do
  for run in s40_${arm}_p3/pole_mass3_s100 s40_${arm}_p3/pole_mass3_s101 s40_${arm}_p3_s102/pole_mass3_s102; do
    s=${run: -3}
    $P -m ganmpc_jax.cli eval $run --episodes 16 --seed $((2000000 + s)) > ${run//\//_}_more.log 2>&1
  done
done
