#!/bin/bash
# session 42: is the cheetah's learned dynamics under-fitted? The model's 10-step open-loop error on
# each iteration's new episodes (dyn_heldout_h, before it is fitted on them) at the first MPC
# iterations, with the paper's 5 dynamics epochs against 20 and 50. Training seed 100 (a tuning
# seed), L2-MPC-S (the fit is the same step in every MPC algorithm; no GAN steps to pay for), the
# torso x2 cheetah with a broken back ankle, 6 iterations, no evaluation. This CPU, core 0.
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s42
cd /work/cells
for N in 5 20 50; do
  F=s42_fit_ndyn$N
  $P -m ganmpc_jax.cli train --task cheetah --algo l2-mpc-s --torso-mass 2 --broken-ankle back --seed 100 \
     --n-mpc 6 --n-dyn $N --no-eval --out $F > $F.log 2>&1
done
