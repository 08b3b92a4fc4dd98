#!/bin/bash
# session 42: two more l2-mpc-s cheetah cells, each started when its core's earlier cell ends, this
# CPU, paper settings: core 0 (nice 19) "M1.5 F0 B1" after l2s_m15.s42.sh, core 1 "M2 F1 B0" after
# gan_m2b.s42.sh. Started late in the session: a cell cut short keeps its trained seeds and saved
# evaluations in /work/cells, and the same command resumes it.
#   usage: bash l2s_more.s42.sh WAIT_FOR_SCRIPT "VARIANT" FOLDER
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s42
cd /work/cells
while pgrep -f "$1" > /dev/null; do sleep 20; done
$P -m ganmpc_jax.cli reproduce --table cheetah --algos l2-mpc-s --variants "$2" --seeds 3 --out $3 > $3.log 2>&1
