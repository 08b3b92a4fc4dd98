#!/bin/bash
# usage: s24_split.sh PID CELLDIR CORE LOG : wait until the cell's 3 seeds are saved, stop the reproduce
# process, then evaluate each seed on its own (a cut loses at most one seed's evaluation)
PID=$1; OUT=$2; CORE=$3; LOG=$4
while true; do
  D=$(ls -d $OUT/runs/cheetah/*/ 2>/dev/null | head -1)
  if [ -n "$D" ] && [ -f $D/seed0/trained.json ] && [ -f $D/seed1/trained.json ] && [ -f $D/seed2/trained.json ]; then break; fi
  sleep 20
done
sleep 15
echo "$(date) trained: $D; stopping $PID" >> $LOG
kill -- -$PID
sleep 5
for k in 0 1 2; do
  echo "$(date) eval seed$k" >> $LOG
  PYTHONPATH=/tmp/snaps/s23 nice -n 5 taskset -c $CORE /work/main/.venv/bin/python -m ganmpc_jax.cli eval $D/seed$k >> $LOG 2>&1
done
echo "$(date) done" >> $LOG
