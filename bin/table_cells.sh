#!/bin/bash
# Table cells run one after another (3 training seeds x 50 evaluation episodes each), each `ganmpc-jax
# reproduce --table TABLE --out FOLDER` in CELLS_DIR (default /work/cells) with FOLDER.log beside it,
# from a snapshot of the package (SNAPSHOT: a folder holding `ganmpc_jax` with `envs/` and `configs/`
# inside, so that a cell keeps the code it started with while the checkout changes), with this
# checkout's .venv. Settings other than the paper's go in CELL_SET (reproduce's `--set`, e.g.
# CELL_SET=n_dyn=20). A cell cut short keeps its trained seeds and saved evaluations; the same command
# resumes it. Merge a finished folder into results/ with bin/keep_cells.py.
#   usage: [CELL_SET=K=V,...] bash bin/table_cells.sh TABLE SNAPSHOT "ALGO|VARIANT|FOLDER" ...
#   e.g.   CELL_SET=n_dyn=20 bash bin/table_cells.sh pendulum /tmp/snaps/s53 "gan-mpc|P4|p53_gan_P4"
set -u
if [ $# -lt 3 ]; then
  echo "usage: bash bin/table_cells.sh TABLE SNAPSHOT \"ALGO|VARIANT|FOLDER\" ... (a table, a snapshot and at least one cell)" >&2
  exit 2
fi
case "$1" in
  cartpole|pendulum|cheetah) T=$1 ;;
  *) echo "bin/table_cells.sh: TABLE '$1' is not one of cartpole, pendulum, cheetah" >&2; exit 2 ;;
esac
if [ ! -d "$2/ganmpc_jax" ]; then
  echo "bin/table_cells.sh: SNAPSHOT '$2' holds no ganmpc_jax/ (copy the package there, with envs/ and configs/ inside)" >&2
  exit 2
fi
P="$(cd "$(dirname "$0")/.." && pwd)/.venv/bin/python"
export PYTHONPATH="$2"
shift 2
SET=()
if [ -n "${CELL_SET:-}" ]; then SET=(--set "$CELL_SET"); fi
mkdir -p "${CELLS_DIR:-/work/cells}" && cd "${CELLS_DIR:-/work/cells}" || exit 1
for cell in "$@"; do
  IFS='|' read -r A V F <<< "$cell"
  echo "$(date -u +%FT%TZ) start $T $A $V ${SET[*]} -> $F"
  $P -m ganmpc_jax.cli reproduce --table $T --algos $A --variants "$V" --seeds 3 "${SET[@]}" --out $F > $F.log 2>&1
  rc=$?  # before the line below: its $(date) would reset $?
  echo "$(date -u +%FT%TZ) end $F rc $rc"
done
