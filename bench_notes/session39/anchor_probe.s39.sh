#!/bin/bash
# session 39: the anchor probe on session 38's three default (next_state) training-seed runs, this CPU, one core
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s39
cd /work/cells
for s in 100 101 102; do
  $P /work/main/bench_notes/session39/anchor_probe.py --episodes 4 --weights 0,0.03,0.3,3,300 s38_f0_next_state/broken_ankle-front_s$s
done > anchor_probe.out 2>&1
