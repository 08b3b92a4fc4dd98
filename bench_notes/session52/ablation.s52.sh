#!/bin/bash
# session 52: the trained policy against the same policy with its learned terminal term removed, on the
# same 8 episodes (evaluation key 500_000 + seed, apart from the table's 1_000_000 + seed), for each
# seed of one table cell run in /work/cells.   usage: bash ablation.s52.sh CELL_FOLDER
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s52
for run in /work/cells/$1/runs/cheetah/*/seed*; do
  echo "$(date -u +%FT%TZ) start $run"
  $P /work/main/bin/diagnose.py --task cheetah --learned-ablation $run --episodes 8
  echo "$(date -u +%FT%TZ) end rc $?"
done
