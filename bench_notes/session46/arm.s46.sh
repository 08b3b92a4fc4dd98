#!/bin/bash
# session 46: one arm of a tuning test on the cheetah's learned term: GAN-MPC, torso x2 with a broken
# back ankle (M2 F1 B0), training seeds 100-102 in one vmapped sweep, paper settings, 8 evaluation
# episodes a seed (evaluation seeds 1_000_000 + seed, as session 45's E = 1 arm, the baseline), then
# each run evaluated with and without its learned term (`bin/diagnose.py --learned-ablation`, key
# 500_000 + seed). Code of 1a37577 from a snapshot (/tmp/snaps/s46), this CPU, one core.
#   usage: bash arm.s46.sh FOLDER "SWEEP ARGS"   e.g. arm.s46.sh s46_ns "--set eval_episodes=8,gen_objective=non_saturating"
F=$1; ARGS=$2
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s46
cd /work/cells
echo "$(date -u +%FT%TZ) start $F: $ARGS"
$P -m ganmpc_jax.cli sweep --task cheetah --algo gan-mpc --torso-mass 2 --broken-ankle back \
   --seeds 3 --first-seed 100 $ARGS --quiet --out $F > $F.log 2>&1
echo "$(date -u +%FT%TZ) sweep $F rc $?"
for run in $F/*_s10[0-2]; do
  $P /work/main/bin/diagnose.py --task cheetah --learned-ablation $run --episodes 8 >> $F.abl.log 2>&1
  echo "$(date -u +%FT%TZ) ablation $run rc $?"
done
