#!/bin/bash
# session 40: how much the learned terminal term changes the MPC's plans, both arms of the
# step-budget probe (bin/diagnose.py --learned-effect, its default 128 + 128 probe states)
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s40
cd /work/main
for arm in gen10 gen100; do for s in 100 101; do
  $P bin/diagnose.py --learned-effect /work/cells/s40_${arm}_p3/pole_mass3_s$s | tail -n 1
done; done > bench_notes/session40/learned_effect.jsonl 2> /work/cells/learned_effect.err
