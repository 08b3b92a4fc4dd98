"""Two sweep folders of the same seeds, side by side: per seed the training rollouts' returns, the
cost weight, the generator loss and the discriminator's accuracy per iteration, and the held-out
relative reward; then the paired rule (above at every seed and mean difference > the per-seed
differences' std, ddof 0).

    python bench_notes/session40/compare_arms.py /work/cells/s40_gen10_p3 /work/cells/s40_gen100_p3
"""

import json
import pathlib
import sys

import numpy as np


def runs(folder):
    out = {}
    for d in sorted(pathlib.Path(folder).iterdir()):
        if not (d / "eval.json").exists():
            continue
        seed = json.load(open(d / "config.json"))["seed"]
        out[seed] = (json.load(open(d / "metrics.json")), json.load(open(d / "eval.json")))
    return out


a, b = (runs(f) for f in sys.argv[1:3])
diffs = []
for seed in sorted(set(a) & set(b)):
    (ma, ea), (mb, eb) = a[seed], b[seed]
    print(f"seed {seed}: held-out {ea['relative_reward']:.3f} -> {eb['relative_reward']:.3f}")
    for key, fmt in (("rollout_return", "{:.0f}"), ("cost_alpha", "{:.4f}"), ("gen_loss", "{:.4f}"),
                     ("disc_accuracy", "{:.2f}")):
        if key in ma and key in mb:
            print(f"  {key}: " + " ".join(fmt.format(v) for v in ma[key]))
            print(f"  {' ' * len(key)}  " + " ".join(fmt.format(v) for v in mb[key]))
    same = np.abs(np.asarray(ma["rollout_return"]) - np.asarray(mb["rollout_return"])) <= 5
    print(f"  training rollouts within 5 of each other in {int(same.sum())} of {same.size} iterations")
    diffs.append(eb["relative_reward"] - ea["relative_reward"])
d = np.asarray(diffs)
print(f"per-seed differences {np.round(d, 3).tolist()}, mean {d.mean():+.3f}, std {d.std():.3f}; "
      f"rule met: {bool((d > 0).all() and d.mean() > d.std())}")
