#!/bin/bash
P=/work/main/.venv/bin/python
for d in /tmp/wt_old /work/main; do
  cd $d
  s=$(date +%s)
  PYTHONPATH=$d JAX_COMPILATION_CACHE_DIR= $P -m pytest -q -p no:cacheprovider tests/test_sweep.py -n 0 --durations=5 -o addopts="-m 'not slow'" > /tmp/cmp_$(basename $d).log 2>&1
  echo "$d $(( $(date +%s) - s )) s" >> /tmp/cmp_sweep.out
done
