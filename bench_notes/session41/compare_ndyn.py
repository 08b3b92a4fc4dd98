"""n_dyn 20 against session 40's default arm, pendulum P3 GAN-MPC, training seeds 100-102: per run the
relative reward over 24 episodes (the sweep's 8, key 1000000 + seed, and 16 more, key 2000000 +
seed), the training dynamics loss and rollout returns per iteration, then the paired rule written in
README.md before the run.

    python bench_notes/session41/compare_ndyn.py /work/cells
"""

import json
import pathlib
import sys

import numpy as np

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "/work/cells")
ARMS = {"s40_gen10": "n_dyn 2 (default; session 40's arm)", "s41_ndyn20": "n_dyn 20"}


def run_dir(arm, seed):
    d = root / f"{arm}_p3" / f"pole_mass3_s{seed}"
    return d if d.exists() else root / f"{arm}_p3_s{seed}" / f"pole_mass3_s{seed}"


table = {}
for arm, name in ARMS.items():
    for seed in (100, 101, 102):
        d = run_dir(arm, seed)
        files = [d / "eval.json", d / f"eval-10-{2000000 + seed}-16.json"]
        recs = [json.load(open(f)) for f in files if f.exists()]
        if len(recs) < 2:
            continue
        returns = np.concatenate([r["returns"] for r in recs])
        table[arm, seed] = float(returns.mean() / recs[0]["demonstrator_return"])
        m = json.load(open(d / "metrics.json"))
        print(f"{name}, seed {seed}: {table[arm, seed]:.3f} over {len(returns)} episodes")
        print("  dyn_loss       " + " ".join(f"{v:.4f}" for v in m["dyn_loss"]))
        print("  rollout_return " + " ".join(f"{v:.0f}" for v in m["rollout_return"]))
        print(f"  cost_alpha end {m['cost_alpha'][-1]:.4f}")
seeds = [s for s in (100, 101, 102) if ("s41_ndyn20", s) in table and ("s40_gen10", s) in table]
d = np.array([table["s41_ndyn20", s] - table["s40_gen10", s] for s in seeds])
if len(d):
    print(f"n_dyn 20 minus the default, seeds {seeds}: {np.round(d, 3).tolist()}, mean {d.mean():+.3f}, "
          f"std {d.std():.3f}; rule met: {bool(len(d) == 3 and (d > 0).all() and d.mean() > d.std())}")
