#!/bin/bash
# session 45: the test of dyn_ensemble whose rule session 44 wrote (BENCHMARKS.md) before running it:
# GAN-MPC, cheetah torso x2 with a broken back ankle (M2 F1 B0), training seeds 100-102 in one vmapped
# sweep, paper settings, 8 evaluation episodes a seed (evaluation seeds 1_000_000 + seed), dyn_ensemble
# E (1 = the paper's single network, 5 = the option). Code of efd7309 from a snapshot (/tmp/snaps/s45),
# this CPU, one core each arm.   usage: bash ens_test.s45.sh E
E=$1
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s45
cd /work/cells
F=s45_ens$E
echo "$(date -u +%FT%TZ) start E=$E -> $F"
$P -m ganmpc_jax.cli sweep --task cheetah --algo gan-mpc --torso-mass 2 --broken-ankle back \
   --seeds 3 --first-seed 100 --set eval_episodes=8,dyn_ensemble=$E --quiet --out $F > $F.log 2>&1
echo "$(date -u +%FT%TZ) end $F rc $?"
