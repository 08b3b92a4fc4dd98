#!/bin/bash
# session 33 probe (a training seed, not a table cell): L2-MPC-S at M1 F1 B0 (beside the GAN-MPC probe, same seed and evaluation key) with the spring-only broken
# back ankle, seed 100, 10 evaluation episodes of 1000 steps; does the MPC lift it off BC's 0.001?
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s33c
cd /work/cells
$P -m ganmpc_jax.cli train --task cheetah --broken-ankle back --algo l2-mpc-s --seed 100 --eval-episodes 10 --out probe_b0_l2s_s100 > probe_b0_l2s_s100.log 2>&1
