#!/bin/bash
# session 47: the learned-term ablation (`bin/diagnose.py --learned-ablation`, 8 episodes, key
# 500_000 + seed) of each run of a finished sweep folder, code of /tmp/snaps/s47, this CPU, one core.
#   usage: bash abl.s47.sh FOLDER
F=$1
export PYTHONPATH=/tmp/snaps/s47
cd /work/cells
for run in $F/*_s[0-9]*; do
  [ -d "$run" ] || continue
  /work/main/.venv/bin/python /work/main/bin/diagnose.py --task cheetah --learned-ablation $run --episodes 8 >> $F.abl.log 2>&1
  echo "$(date -u +%FT%TZ) ablation $run rc $?"
done
