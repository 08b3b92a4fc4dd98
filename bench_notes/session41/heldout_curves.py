"""The held-out dynamics metrics per iteration for n_dyn 2 and 20 (heldout_dyn.s41.sh's runs, seed
100, and heldout_more.s41.sh's, seeds 101-102):
dyn_heldout (one-step, dyn_loss's units) and dyn_heldout_h (open-loop after the horizon, in
observation stds), both on the iteration's new episodes before the fit, with dyn_loss and the
training rollouts' return.

    python bench_notes/session41/heldout_curves.py /work/cells
"""

import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "/work/cells")
for seed in (100, 101, 102):
    for nd in (2, 20):
        folder = root / (f"s41_heldout_ndyn{nd}" + ("" if seed == 100 else f"_s{seed}"))
        f = folder / f"pole_mass3_s{seed}" / "metrics.json"
        if not f.exists():
            continue
        m = json.load(open(f))
        print(f"n_dyn {nd}, training seed {seed}")
        for key, fmt in (("dyn_heldout", "{:.5f}"), ("dyn_heldout_h", "{:.4f}"), ("dyn_loss", "{:.5f}"),
                         ("rollout_return", "{:.0f}")):
            print(f"  {key:15s}" + " ".join(fmt.format(v) for v in m[key]))
        h = m["dyn_heldout_h"]
        print(f"  dyn_heldout_h: mean of iterations 2-5 {sum(h[1:5]) / 4:.4f}, of 6-10 {sum(h[5:]) / len(h[5:]):.4f}")
