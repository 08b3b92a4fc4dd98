#!/bin/bash
# Cheetah table cells (paper settings) one after another: bin/table_cells.sh with TABLE cheetah.
#   usage: bash bin/cheetah_cells.sh SNAPSHOT "ALGO|VARIANT|FOLDER" ...
#   e.g.   bash bin/cheetah_cells.sh /tmp/snaps/s52 "gan-mpc-partial|M1.25 F1 B0|ch52_part_M125F1B0"
exec bash "$(dirname "$0")/table_cells.sh" cheetah "$@"
