#!/bin/bash
# session 52: cheetah cells run one after another on one core of this CPU, paper settings, 3 training
# seeds x 50 evaluation episodes, from a snapshot of main (/tmp/snaps/s52, code of a296c00, the same as 0f57262: ganmpc_jax with envs/ and
# configs/ inside).
# A cell cut short keeps its trained seeds and saved evaluations in /work/cells; the same command resumes it.
#   usage: bash cells.s52.sh "ALGO VARIANT FOLDER" ...   e.g. "gan-mpc-partial|M1.25 F1 B0|ch52_part_M125F1B0"
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s52
cd /work/cells
for cell in "$@"; do
  IFS='|' read -r A V F <<< "$cell"
  echo "$(date -u +%FT%TZ) start $A $V -> $F"
  $P -m ganmpc_jax.cli reproduce --table cheetah --algos $A --variants "$V" --seeds 3 --out $F > $F.log 2>&1
  echo "$(date -u +%FT%TZ) end $F rc $?"
done
