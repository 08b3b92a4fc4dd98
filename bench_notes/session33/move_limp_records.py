"""Session 33: move the cheetah table's broken-ankle records out of results/cheetah.json.

They were measured when ``broken_ankle="front"|"back"`` took the foot's motor away as well as its
spring (before af9ed36); that imitator is now ``front_limp``/``back_limp``, which the paper's table
has not. The records keep every figure; only their variant and label say what was simulated.
Run once from the repository root: ``python bench_notes/session33/move_limp_records.py``.
"""

import json
import pathlib

table = pathlib.Path("results/cheetah.json")
kept_path = pathlib.Path("bench_notes/session33/limp_ankle_records.json")
records = json.loads(table.read_text())
keep, limp = [], []
for r in records:
    ankle = r["variant"].get("broken_ankle")
    if ankle in ("front", "back"):
        r = dict(r, variant=dict(r["variant"], broken_ankle=ankle + "_limp"),
                 label=r["label"].replace("F0", "Flimp").replace("B0", "Blimp"))
        limp.append(r)
    else:
        keep.append(r)
kept_path.write_text(json.dumps(limp, indent=1))
table.write_text(json.dumps(keep, indent=1))
for r in limp:
    print(f"{r['label']:<14} {r['algo']:<10} {r['mean']:.3f} +- {r['std']:.3f} [{r['device']}] {r['date']}")
print(f"moved {len(limp)} record(s) to {kept_path}; {len(keep)} stay in {table}")
