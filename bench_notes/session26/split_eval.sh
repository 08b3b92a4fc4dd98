#!/bin/bash
# usage: split_eval.sh PGID CELLDIR SNAPSHOT LOG : wait until the cell's 3 seeds are saved, stop the
# reproduce process (group PGID), then evaluate seed0 on core 0 and seed1 on core 1 side by side,
# seed2 after seed0 (`ganmpc-jax eval` writes the file the cell's `reproduce` reads back)
PGID=$1; OUT=$2; SNAP=$3; LOG=$4
while true; do
  D=$(ls -d $OUT/runs/cheetah/*/ 2>/dev/null | head -1)
  if [ -n "$D" ] && [ -f $D/seed0/trained.json ] && [ -f $D/seed1/trained.json ] && [ -f $D/seed2/trained.json ]; then break; fi
  sleep 20
done
sleep 15
echo "$(date) trained: $D; stopping $PGID" >> $LOG
kill -- -$PGID
sleep 5
ev() { echo "$(date) eval seed$1 on core $2" >> $LOG
       PYTHONPATH=$SNAP nice -n 5 taskset -c $2 /work/main/.venv/bin/python -m ganmpc_jax.cli eval $D/seed$1 >> $LOG 2>&1
       echo "$(date) seed$1 done" >> $LOG; }
(ev 0 0; ev 2 0) &
ev 1 1
wait
echo "$(date) done" >> $LOG
