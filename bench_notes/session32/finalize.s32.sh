#!/bin/bash
# session 32: after the L2-MPC-S and partially observed GAN-MPC M1.5 F1 B1 cells are assembled, copy their records and merge them into results/
set -e
cd /work/main
for c in ${CELLS:-ch32_l2s_m15 ch32_partial_m15}; do
  d=bench_notes/session32/$c; mkdir -p $d
  cp /work/cells/$c/cheetah.json $d/ 2>/dev/null || true
  cp /work/cells/$c.log $d/reproduce.log
  for s in /work/cells/$c/runs/cheetah/*/seed*; do
    mkdir -p $d/$(basename $s); cp $s/config.json $s/metrics.json $s/trained.json $s/eval-*.json $d/$(basename $s)/
  done
  .venv/bin/ganmpc-jax reproduce --table cheetah --merge /work/cells/$c --out results
done
