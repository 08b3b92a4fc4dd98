#!/bin/bash
# session 49: cheetah cells run one after another on one core of this CPU, paper settings, 3 training
# seeds x 50 evaluation episodes, from a snapshot of main (/tmp/snaps/s49, code of 0f57262: ganmpc_jax with envs/ and
# configs/ inside).
# A cell cut short keeps its trained seeds and saved evaluations in /work/cells; the same command resumes it.
#   usage: bash cells.s49.sh "ALGO VARIANT FOLDER" ...   e.g. "gan-mpc-partial|M1.25 F0 B1|ch49_part_M125F0B1"
# The loop that ran is bin/cheetah_cells.sh's (this checkout's .venv, cells in /work/cells).
exec bash "$(dirname "$0")/../../bin/cheetah_cells.sh" /tmp/snaps/s49 "$@"
