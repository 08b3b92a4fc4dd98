#!/bin/bash
# session 40: the follow-up of gen100_more.s40.sh split over two cores (its loop was stopped after the
# seed-102 gen_steps-100 sweep started, to run the rest on both cores): `more_evals.s40.sh ARM [WAIT_PID...]`
# waits for the given processes, (gen10 only) trains seed 102 for the default arm, then evaluates
# 16 new episodes (key 2000000 + seed) of the arm's three runs.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s40
cd /work/cells
arm=$1; shift
for pid in "$@"; do while kill -0 $pid 2>/dev/null; do sleep 20; done; done
if [ $arm = gen10 ]; then
  $P -m ganmpc_jax.cli sweep --task pendulum --algo gan-mpc --pole-mass 3 --seeds 1 --first-seed 102 \
     --set eval_episodes=8 --out s40_gen10_p3_s102 > s40_gen10_p3_s102.log 2>&1
fi
for run in s40_${arm}_p3/pole_mass3_s100 s40_${arm}_p3/pole_mass3_s101 s40_${arm}_p3_s102/pole_mass3_s102; do
  s=${run: -3}
  $P -m ganmpc_jax.cli eval $run --episodes 16 --seed $((2000000 + s)) > ${run//\//_}_more.log 2>&1
done
