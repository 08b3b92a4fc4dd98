"""The step budget's follow-up: per arm and training seed, the relative reward over 24 episodes (the
8 of the sweep, key 1000000 + seed, and 16 more, key 2000000 + seed), then the paired rule of
README.md against the default arm.

    python bench_notes/session40/followup.py /work/cells
"""

import json
import pathlib
import sys

import numpy as np

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "/work/cells")
ARMS = {"gen10": "gen_steps 10 (default)", "gen100": "gen_steps 100", "fresh100": "gen_steps 100, fresh windows"}


def run_dir(arm, seed):
    d = root / f"s40_{arm}_p3" / f"pole_mass3_s{seed}"
    return d if d.exists() else root / f"s40_{arm}_p3_s{seed}" / f"pole_mass3_s{seed}"


table = {}
for arm in ARMS:
    for seed in (100, 101, 102):
        d = run_dir(arm, seed)
        files = [d / "eval.json", d / f"eval-10-{2000000 + seed}-16.json"]
        recs = [json.load(open(f)) for f in files if f.exists()]
        if not recs:
            continue
        returns = np.concatenate([r["returns"] for r in recs])
        table[arm, seed] = (float(returns.mean() / recs[0]["demonstrator_return"]), len(returns),
                            recs[0]["relative_reward"])
print("| arm | seed 100 | seed 101 | seed 102 | mean |")
print("|---|---|---|---|---|")
for arm, name in ARMS.items():
    cells = [table.get((arm, s)) for s in (100, 101, 102)]
    shown = [f"{c[0]:.3f} ({c[1]} ep; first 8: {c[2]:.3f})" if c else "not run" for c in cells]
    done = [c[0] for c in cells if c]
    print(f"| {name} | " + " | ".join(shown) + f" | {np.mean(done):.3f} over {len(done)} |")
for arm in ("gen100", "fresh100"):
    seeds = [s for s in (100, 101, 102) if (arm, s) in table and ("gen10", s) in table]
    d = np.array([table[arm, s][0] - table["gen10", s][0] for s in seeds])
    if len(d):
        print(f"{ARMS[arm]} minus the default, seeds {seeds}: {np.round(d, 3).tolist()}, mean {d.mean():+.3f}, "
              f"std {d.std():.3f}; rule met: {bool(len(d) == 3 and (d > 0).all() and d.mean() > d.std())}")
