"""Where does a trained pendulum run's plan end, with and without its learned terminal term?

For the states and plans of ``bin/diagnose.py --learned-effect`` (``diagnose.effect_plans``: 64
demonstrator and 64 replay-set states, key 0, planned with the trained cost and with the learned
term removed), prints per state set the mean of the plan's last planned height (observation 0,
cos of the pole angle: 1 upright, -1 hanging), the share of plans ending upright (height > 0.9),
and the mean planned action and its mean magnitude.

    python bench_notes/session23/plan_height.py RUN_DIR [RUN_DIR ...]
"""

import json
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "bin"))
from diagnose import effect_plans  # noqa: E402

for run_dir in sys.argv[1:]:
    _, _, sets = effect_plans(run_dir, 128)
    out = {"run": run_dir}
    for name, starts, trained, ablated in sets:
        row = {"start_height": float(np.mean(starts[:, 0]))}
        for tag, p in (("trained", trained), ("without_learned", ablated)):
            end = np.asarray(p.xs[:, -1, 0])
            row[tag] = dict(end_height=float(end.mean()), ends_upright=float((end > 0.9).mean()),
                            mean_action=float(np.asarray(p.us).mean()),
                            mean_abs_action=float(np.abs(np.asarray(p.us)).mean()))
        out[name] = row
    print(json.dumps(out), flush=True)
