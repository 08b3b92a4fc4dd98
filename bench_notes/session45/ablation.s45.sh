#!/bin/bash
# session 45: does GAN-MPC's learned terminal term help the cheetah in closed loop? Each of the
# dyn_ensemble test's E = 1 runs (GAN-MPC M2 F1 B0, training seeds 100-102, paper settings) evaluated
# with and without its learned term on the same 8 episodes (evaluation key 500_000 + seed, a tuning
# key), `bin/diagnose.py --learned-ablation` (code of this session's commit that added it), this CPU.
P=/work/main/.venv/bin/python
cd /work/cells
for s in 100 101 102; do
  $P /work/main/bin/diagnose.py --task cheetah --learned-ablation s45_ens1/broken_ankle-back_torso_mass2_s$s --episodes 8
done
