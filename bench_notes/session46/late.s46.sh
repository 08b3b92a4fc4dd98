#!/bin/bash
# session 46, late: two more arms of the learned-term test (GAN-MPC M2 F1 B0, training seeds 100-102,
# 8 episodes a seed, evaluation seeds 1_000_000 + seed), sweep only (no ablation: the session's end),
# one core each, snapshot /tmp/snaps/s46.   usage: bash late.s46.sh FOLDER "SWEEP ARGS"
F=$1; ARGS=$2
export PYTHONPATH=/tmp/snaps/s46
cd /work/cells
echo "$(date -u +%FT%TZ) start $F: $ARGS"
/work/main/.venv/bin/python -m ganmpc_jax.cli sweep --task cheetah --algo gan-mpc --torso-mass 2 --broken-ankle back \
   --seeds 3 --first-seed 100 $ARGS --quiet --out $F > $F.log 2>&1
echo "$(date -u +%FT%TZ) sweep $F rc $?"
