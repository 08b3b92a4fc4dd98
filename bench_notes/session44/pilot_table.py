"""Session 44's ensemble pilot, per iteration: the two runs' own metrics side by side (one network,
fitdata.s44.sh; five, ens_pilot.s44.sh) and their 8-episode evaluations.

    python bench_notes/session44/pilot_table.py /work/cells/s44_fitdata /work/cells/s44_fitdata_ens5
"""
import json
import pathlib
import sys

KEYS = ("dyn_heldout_h", "dyn_fitted_h", "rollout_return", "wall_s")


def rows(run):
    return [json.loads(line) for line in (pathlib.Path(run) / "metrics.jsonl").read_text().splitlines() if line.strip()]


def main(a, b):
    ra, rb = rows(a), rows(b)
    print("| iteration | " + " | ".join(f"{k}: 1 / 5" for k in KEYS) + " |")
    print("|---" * (len(KEYS) + 1) + "|")
    for x, y in zip(ra, rb):
        print(f"| {x['iteration']} | " + " | ".join(f"{x[k]:.3g} / {y[k]:.3g}" for k in KEYS) + " |")
    for k in ("dyn_heldout_h", "rollout_return"):
        ma = sum(r[k] for r in ra[1:]) / (len(ra) - 1)
        mb = sum(r[k] for r in rb[1:]) / (len(rb) - 1)
        print(f"mean over iterations 2-{len(ra)}, {k}: {ma:.3f} (1) / {mb:.3f} (5)")
    for run in (a, b):
        for f in sorted(pathlib.Path(run).glob("eval*.json")):
            e = json.loads(f.read_text())
            print(run, f.name, {k: e.get(k) for k in ("relative_reward", "relative_std", "episodes", "seed", "run_s", "compile_s")})


if __name__ == "__main__":
    main(*sys.argv[1:3])
