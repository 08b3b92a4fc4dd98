"""Session 42: the cheetah's dynamics fit by epochs (cheetah_fit.s42.sh's runs), one table.

    python bench_notes/session42/fit_table.py [bench_notes/session42/cheetah_fit]

Per iteration and arm: the fit's loss on its last minibatch of 128 (dyn_loss), the model's one-step loss on the
iteration's new episodes before it is fitted on them (dyn_heldout, the same units) and its 10-step
open-loop error there in observation stds (dyn_heldout_h), and the training rollout's return.
"""
import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).parent / "cheetah_fit")
arms = sorted((p for p in root.iterdir() if p.is_dir()), key=lambda p: int(p.name.removeprefix("ndyn")))
rows = {p.name: [json.loads(line) for line in (p / "metrics.jsonl").read_text().splitlines()] for p in arms}
print("| iteration | " + " | ".join(f"{a}: dyn_loss / dyn_heldout / dyn_heldout_h / return" for a in rows) + " |")
print("|---|" + "---|" * len(rows))
for i in range(max(len(r) for r in rows.values())):
    cells = []
    for r in rows.values():
        m = r[i] if i < len(r) else None
        cells.append("—" if m is None else
                     f"{m['dyn_loss']:.4f} / {m['dyn_heldout']:.3f} / {m['dyn_heldout_h']:.3f} / {m['rollout_return']:.1f}")
    print(f"| {i + 1} | " + " | ".join(cells) + " |")
for a, r in rows.items():
    late = r[1:]
    mean = lambda k: sum(m[k] for m in late) / len(late)  # noqa: E731
    print(f"{a}, iterations 2-{len(r)}: dyn_loss {mean('dyn_loss'):.4f}, dyn_heldout {mean('dyn_heldout'):.3f}, "
          f"dyn_heldout_h {mean('dyn_heldout_h'):.3f}, return {mean('rollout_return'):.1f}")
