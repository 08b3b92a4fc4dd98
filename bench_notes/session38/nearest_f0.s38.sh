#!/bin/bash
# session 38 (rerun of session 37's, lost to a restart): track_target nearest_demo against the default (N_Psi's path), GAN-MPC M1 F0 B1,
# training seeds 100-102, 8 episodes a seed, this CPU, one core; the arms one after the other
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s38
cd /work/cells
for arm in nearest_demo next_state; do
  $P -m ganmpc_jax.cli sweep --task cheetah --algo gan-mpc --broken-ankle front --seeds 3 --first-seed 100 \
    --out s38_f0_$arm --set track_target=$arm,eval_episodes=8 --quiet > s38_f0_$arm.log 2>&1
done
