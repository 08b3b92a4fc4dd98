"""The held-out dynamics metrics per iteration for n_dyn 2 and 20 (heldout_dyn.s41.sh's runs):
dyn_heldout (one-step, dyn_loss's units) and dyn_heldout_h (open-loop after the horizon, in
observation stds), both on the iteration's new episodes before the fit, with dyn_loss and the
training rollouts' return.

    python bench_notes/session41/heldout_curves.py /work/cells
"""

import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "/work/cells")
for nd in (2, 20):
    m = json.load(open(root / f"s41_heldout_ndyn{nd}" / "pole_mass3_s100" / "metrics.json"))
    print(f"n_dyn {nd}, training seed 100")
    for key, fmt in (("dyn_heldout", "{:.5f}"), ("dyn_heldout_h", "{:.4f}"), ("dyn_loss", "{:.5f}"),
                     ("rollout_return", "{:.0f}")):
        print(f"  {key:15s}" + " ".join(fmt.format(v) for v in m[key]))
