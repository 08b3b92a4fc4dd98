#!/bin/bash
# session 42: the l2-mpc-s cheetah cell M1.5 F1 B0 (torso x1.5, broken back ankle; the row has BC and
# GAN-MPC only), this CPU, core 0 at nice 19 (the interactive work keeps that core first), paper settings.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s42
cd /work/cells
V="M1.5 F1 B0"; F=ch42_l2s_M15F1B0
$P -m ganmpc_jax.cli reproduce --table cheetah --algos l2-mpc-s --variants "$V" --seeds 3 --out $F > $F.log 2>&1
