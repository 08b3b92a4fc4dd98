#!/bin/bash
# session 45: cheetah cells run one after another on one core of this CPU, paper settings, 3 training
# seeds x 50 evaluation episodes, from a snapshot of main (/tmp/snaps/s45, code of efd7309: ganmpc_jax with envs/ and
# configs/ inside).
# A cell cut short keeps its trained seeds and saved evaluations in /work/cells; the same command resumes it.
#   usage: bash cells.s45.sh "ALGO VARIANT FOLDER" ...   e.g. "l2-mpc-s|M2 F0 B1|ch45_l2s_M2F0B1"
# The loop that ran is bin/cheetah_cells.sh's (this checkout's .venv, cells in /work/cells).
exec bash "$(dirname "$0")/../../bin/cheetah_cells.sh" /tmp/snaps/s45 "$@"
