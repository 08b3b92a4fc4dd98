#!/bin/bash
# session 31: the partially observed cell's seed 2 evaluated on core 1 while its reproduce (core 0) evaluates seeds 0 and 1;
# then that reproduce is stopped after seed 1 and run again, which assembles the cell from the three saved evaluations.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s31
cd /work/cells
until grep -q "trained in" ch_partial.log; do sleep 15; done
cell=$(ls -d ch_partial/runs/cheetah/M1_F1_B1_gan-mpc-partial_*)
$P -m ganmpc_jax.cli eval /work/cells/$cell/seed2 > ch_partial_seed2.log 2>&1
until grep -q "seed(s) 1 evaluated in" ch_partial.log; do sleep 10; done
pkill -f "out ch_partial$" ; sleep 5; pkill -f "variants M1 F1 B1 --seeds 3 --out ch_partial"; sleep 5
$P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc-partial --variants "M1 F1 B1" --seeds 3 --out ch_partial > ch_partial.assemble.log 2>&1
CELLS=ch_partial ./finalize.s31.sh > finalize_partial.log 2>&1
