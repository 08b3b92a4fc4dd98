#!/bin/bash
# session 45: the same closed-loop ablation on two table runs of one body and seed (M2 F0 B1, table
# seed 0: GAN-MPC from session 44's cell, L2-MPC-S from this session's), a diagnosis of table runs,
# nothing chosen from it; evaluation key 500_000 (a tuning key, apart from the tables' 1_000_000 + seed).
P=/work/main/.venv/bin/python
cd /work/cells
for R in ch44_gan_M2F0B1/runs/cheetah/M2_F0_B1_gan-mpc_38ee9f20c9/seed0 ch45_l2s_M2F0B1/runs/cheetah/M2_F0_B1_l2-mpc-s_4c455fb400/seed0; do
  $P /work/main/bin/diagnose.py --task cheetah --learned-ablation $R --episodes 8
done
