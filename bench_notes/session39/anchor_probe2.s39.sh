#!/bin/bash
# session 39: the anchor probe's seeds 101 and 102 (cut at seed 100 to free a core), weights 0, 0.3, 3; this CPU, one core
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s39
cd /work/cells
for s in 101 102; do
  $P /work/main/bench_notes/session39/anchor_probe.py --episodes 4 --weights 0,0.3,3 s38_f0_next_state/broken_ankle-front_s$s
done > anchor_probe2.out 2>&1
