#!/bin/bash
# session 44: the pilot's two runs (fitdata.s44.sh: one network; ens_pilot.s44.sh: dyn_ensemble=5)
# evaluated on the same 8 episodes of 1000 steps, evaluation key 500000 (a tuning key, apart from the
# tables' 1000000 + s). One training seed and 8 episodes: a pilot, not the test. This CPU, one core.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s44b
cd /work/cells
while pgrep -f -- "--out s44_fitdata_ens5$" > /dev/null; do sleep 20; done
for F in s44_fitdata s44_fitdata_ens5; do
  echo "$(date -u +%FT%TZ) eval $F"
  $P -m ganmpc_jax.cli eval $F --episodes 8 --seed 500000 > $F.eval.log 2>&1
  tail -n 3 $F.eval.log
done
echo "$(date -u +%FT%TZ) done"
