#!/bin/bash
# session 44: cheetah cells run one after another on one core of this CPU, paper settings, 3 training
# seeds x 50 evaluation episodes, from a snapshot of main (/tmp/snaps/s44: ganmpc_jax with envs/ and
# configs/ inside). Session 42's cells of the same rows (and session 43's reruns of them) were cut by machine restarts and are rerun here.
# A cell cut short keeps its trained seeds and saved evaluations in /work/cells; the same command resumes it.
#   usage: bash cells.s44.sh "ALGO VARIANT FOLDER" ...   e.g. "gan-mpc|M2 F0 B1|ch44_gan_M2F0B1"
# The loop that ran is bin/cheetah_cells.sh's (this checkout's .venv, cells in /work/cells).
exec bash "$(dirname "$0")/../../bin/cheetah_cells.sh" /tmp/snaps/s44 "$@"
