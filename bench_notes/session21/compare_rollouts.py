"""Where do the MPC algorithms of one table row part ways? For every row of ``results/<table>.json``
and every pair of MPC algorithms recorded there with the same seeds, prints per seed the training
iterations whose real-env rollout returns agree to within TOL (default 5, 1% of the most a
500-step pendulum rollout can return), the first iteration where they differ, and the seeds'
held-out means.

    python bench_notes/session21/compare_rollouts.py [results/pendulum.json [TOL]]

The algorithms differ only in the loss that trains the learned terminal term (GAN, L2 on states,
L2 on states and actions): where that term decides nothing, their rollouts are the same numbers.
"""

import itertools
import json
import sys

import numpy as np

path = sys.argv[1] if len(sys.argv) > 1 else "results/pendulum.json"
tol = float(sys.argv[2]) if len(sys.argv) > 2 else 5.0
records = [r for r in json.load(open(path)) if r["algo"] != "bc" and "rollout_return" in r.get("metrics", {})]
for label in dict.fromkeys(r["label"] for r in records):
    row = {r["algo"]: r for r in records if r["label"] == label}
    for a, b in itertools.combinations(sorted(row), 2):
        ra, rb = row[a], row[b]
        if ra["seeds"] != rb["seeds"]:
            continue
        x, y = np.asarray(ra["metrics"]["rollout_return"]), np.asarray(rb["metrics"]["rollout_return"])
        same = np.abs(x - y) <= tol
        print(f"{label}: {a} vs {b}: {int(same.sum())} of {same.size} iterations agree to within {tol:g}")
        for k, s in enumerate(ra["seeds"]):
            first = int(np.argmin(same[k])) + 1 if not same[k].all() else None
            print(f"  seed {s}: {int(same[k].sum())}/{same.shape[1]} agree, first differs at iteration {first}; "
                  f"held-out {ra['seed_means'][k]:.3f} vs {rb['seed_means'][k]:.3f}; "
                  f"rollouts {np.round(x[k]).astype(int).tolist()} vs {np.round(y[k]).astype(int).tolist()}")
