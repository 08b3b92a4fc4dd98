#!/bin/bash
# session 38: 24 new episodes (key 3000000 + seed) for each trained run of one probe arm, this CPU, one core
# usage: eval_more.s38.sh <arm>   (nearest_demo | next_state)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s38
cd /work/cells
for s in 100 101 102; do
  $P -m ganmpc_jax.cli eval --episodes 24 --seed $((3000000 + s)) s38_f0_$1/broken_ankle-front_s$s >> eval_more_$1.log 2>&1
done
