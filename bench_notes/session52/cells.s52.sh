#!/bin/bash
# session 52: cheetah cells run one after another on one core of this CPU, paper settings, 3 training
# seeds x 50 evaluation episodes, from a snapshot of main (/tmp/snaps/s52, code of a296c00, the same as 0f57262: ganmpc_jax with envs/ and
# configs/ inside).
# A cell cut short keeps its trained seeds and saved evaluations in /work/cells; the same command resumes it.
#   usage: bash cells.s52.sh "ALGO VARIANT FOLDER" ...   e.g. "gan-mpc-partial|M1.25 F1 B0|ch52_part_M125F1B0"
# The loop that ran is bin/cheetah_cells.sh's (this checkout's .venv, cells in /work/cells).
exec bash "$(dirname "$0")/../../bin/cheetah_cells.sh" /tmp/snaps/s52 "$@"
