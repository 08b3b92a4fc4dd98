#!/bin/bash
# session 49: one arm of the test of the occupancy value as the cheetah's terminal term: GAN-MPC,
# torso x2 with a broken back ankle (M2 F1 B0) unless VARIANT ARGS say otherwise, 3 training seeds from
# FIRST in one vmapped sweep, paper settings, 8 evaluation episodes a seed (evaluation seeds
# 1_000_000 + seed), then, with ABL=1, each run evaluated with and without its learned term
# (`bin/diagnose.py --learned-ablation`, key 500_000 + seed). Code of 0f57262 from a snapshot
# (/tmp/snaps/s49), this CPU, one core.
#   usage: bash arm.s49.sh FOLDER FIRST "SWEEP ARGS" [ABL]
#   e.g.   bash arm.s49.sh s49_tv10_bw1 100 "--set eval_episodes=8,terminal_value=10,value_bandwidth=1.0"
F=$1; FIRST=$2; ARGS=$3; ABL=${4:-0}
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s49
cd /work/cells
echo "$(date -u +%FT%TZ) start $F: seeds from $FIRST, $ARGS"
case "$ARGS" in *--torso-mass*) V="";; *) V="--torso-mass 2 --broken-ankle back";; esac
$P -m ganmpc_jax.cli sweep --task cheetah --algo gan-mpc $V \
   --seeds 3 --first-seed $FIRST $ARGS --quiet --out $F > $F.log 2>&1
echo "$(date -u +%FT%TZ) sweep $F rc $?"
[ "$ABL" = 1 ] || exit 0
for run in $F/*_s[0-9]*; do
  [ -d "$run" ] || continue
  $P /work/main/bin/diagnose.py --task cheetah --learned-ablation $run --episodes 8 >> $F.abl.log 2>&1
  echo "$(date -u +%FT%TZ) ablation $run rc $?"
done
