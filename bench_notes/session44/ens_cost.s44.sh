#!/bin/bash
# session 44: what a 5-network dynamics ensemble costs the MPC, against one network, measured back to
# back in one command on one core of this CPU: cheetah torso x2, a policy just initialised (seed 100,
# preset paper), 4 episodes x 100 steps vmapped, the BC guess, no convergence exit, parallel line
# search (the tables' planner). Output: ens_cost.s44.log beside this script.
cd /work/main
for E in 1 5; do
  echo "dyn_ensemble=$E"
  taskset -c 0 .venv/bin/python bin/bench_mpc.py fresh:cheetah:torso_mass=2:dyn_ensemble=$E --episodes 4 --length 100 \
      --variants bc:none:parallel --json bench_notes/session44/ens_cost_E$E.json | grep -v "^|"
done
