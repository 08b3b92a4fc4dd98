"""The cost weight's path, the training rollouts and the evaluation of each point of a sweep folder.

    python bench_notes/session35/alpha_paths.py /work/cells/s35_alpha_p3 [...]

Reads each point's metrics.json (per-iteration training metrics) and the sweep's summary.json."""

import json
import pathlib
import sys

for out in map(pathlib.Path, sys.argv[1:]):
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else {}
    evaluated = {r["name"]: r for r in summary.get("runs", [])}
    print(f"# {out.name}")
    for point in sorted(p for p in out.iterdir() if (p / "metrics.json").exists()):
        m = json.loads((point / "metrics.json").read_text())
        rec = evaluated.get(point.name)
        ev = f"{rec['relative_reward']:.3f} +- {rec['relative_std']:.3f}" if rec else "not evaluated"
        print(f"{point.name}: relative reward {ev}")
        print("  cost_alpha     " + " ".join(f"{x:.4f}" for x in m["cost_alpha"]))
        print("  rollout_return " + " ".join(f"{x:.0f}" for x in m["rollout_return"]))
        print("  disc_accuracy  " + " ".join(f"{x:.2f}" for x in m["disc_accuracy"]))
