#!/bin/bash
# Cheetah table cells run one after another (paper settings, 3 training seeds x 50 evaluation episodes),
# each `ganmpc-jax reproduce --out FOLDER` in CELLS_DIR (default /work/cells) with FOLDER.log beside it,
# from a snapshot of the package (SNAPSHOT: a folder holding `ganmpc_jax` with `envs/` and `configs/`
# inside, so that a cell keeps the code it started with while the checkout changes), with this
# checkout's .venv. A cell cut short keeps its trained seeds and saved evaluations; the same command
# resumes it. Merge a finished folder into results/ with bin/keep_cells.py.
#   usage: bash bin/cheetah_cells.sh SNAPSHOT "ALGO|VARIANT|FOLDER" ...
#   e.g.   bash bin/cheetah_cells.sh /tmp/snaps/s52 "gan-mpc-partial|M1.25 F1 B0|ch52_part_M125F1B0"
set -u
if [ $# -lt 2 ]; then
  echo "usage: bash bin/cheetah_cells.sh SNAPSHOT \"ALGO|VARIANT|FOLDER\" ... (a snapshot and at least one cell)" >&2
  exit 2
fi
if [ ! -d "$1/ganmpc_jax" ]; then
  echo "bin/cheetah_cells.sh: SNAPSHOT '$1' holds no ganmpc_jax/ (copy the package there, with envs/ and configs/ inside)" >&2
  exit 2
fi
P="$(cd "$(dirname "$0")/.." && pwd)/.venv/bin/python"
export PYTHONPATH="$1"
shift
mkdir -p "${CELLS_DIR:-/work/cells}" && cd "${CELLS_DIR:-/work/cells}" || exit 1
for cell in "$@"; do
  IFS='|' read -r A V F <<< "$cell"
  echo "$(date -u +%FT%TZ) start $A $V -> $F"
  $P -m ganmpc_jax.cli reproduce --table cheetah --algos $A --variants "$V" --seeds 3 --out $F > $F.log 2>&1
  rc=$?  # before the line below: its $(date) would reset $?
  echo "$(date -u +%FT%TZ) end $F rc $rc"
done
