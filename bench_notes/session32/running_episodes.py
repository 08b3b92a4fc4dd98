"""Per cheetah cell of results/cheetah.json: how many of its 150 evaluation episodes run (return above
a threshold, default 600 of the demonstrator's ~804), and the mean relative reward of the rest.

    python bench_notes/session32/running_episodes.py [--threshold 600]
"""
import argparse
import json
import pathlib

import numpy as np

from ganmpc_jax.reproduce import ALGOS

p = argparse.ArgumentParser()
p.add_argument("--threshold", type=float, default=600.0)
p.add_argument("--results", default=str(pathlib.Path(__file__).resolve().parents[2] / "results" / "cheetah.json"))
a = p.parse_args()
rows = json.loads(pathlib.Path(a.results).read_text())
print(f"| imitator | algo | device | mean | episodes above {a.threshold:.0f} (of seeds x 50) | relative reward of the others |")
print("|---|---|---|---:|---:|---:|")
for r in sorted(rows, key=lambda r: (r["label"], ALGOS.index(r["algo"]))):
    ret = np.asarray(r["returns"])
    run = ret > a.threshold
    rest = ret[~run].mean() / r["demonstrator_return"] if (~run).any() else float("nan")
    print(f"| {r['label']} | {r['algo']} | {r['device']} | {r['mean']:.3f} | {int(run.sum())} "
          f"({' / '.join(str(int(x)) for x in run.sum(axis=1))}) | {rest:.3f} |")
