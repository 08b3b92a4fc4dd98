#!/bin/bash
# session 39: GAN-MPC M1 F0 B1 trained with action_weight 0 (no anchor to the BC plan), training seed $1, 8 episodes; this CPU
P=/work/main/.venv/bin/python
export PYTHONPATH=/tmp/snaps/s39
cd /work/cells
$P -m ganmpc_jax.cli sweep --task cheetah --algo gan-mpc --broken-ankle front --seeds 1 --first-seed $1 \
  --action-weight 0 --out s39_f0_w0_s$1 --set eval_episodes=8 --quiet > s39_f0_w0_s$1.log 2>&1
