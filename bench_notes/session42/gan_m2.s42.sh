#!/bin/bash
# session 42: the gan-mpc cheetah cell M2 F1 B0 (torso x2 with a broken back ankle; the row's first
# MPC cell), this CPU, one core, paper settings. M2 F0 B1 followed it on the same core
# (gan_m2b.s42.sh).
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s42
cd /work/cells
for V in "M2 F1 B0"; do
  F=ch42_gan_$(echo "$V" | tr -d ' .')
  $P -m ganmpc_jax.cli reproduce --table cheetah --algos gan-mpc --variants "$V" --seeds 3 --out $F > $F.log 2>&1
done
