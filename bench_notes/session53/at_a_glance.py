"""The counts of BENCHMARKS.md's "At a glance": per table, cells measured, GAN-MPC cells at or above
the paper's mean, and GAN-MPC's rows against each baseline by `reproduce.compare_rows`.
    python bench_notes/session53/at_a_glance.py"""
import collections
import json

from ganmpc_jax import reproduce

for table in ("cartpole", "pendulum", "cheetah"):
    recs = json.load(open(f"results/{table}.json"))
    print(f"{table}: {len(recs)} cells")
    for algo in ("gan-mpc", "gan-mpc-partial"):
        cells = [r for r in recs if r["algo"] == algo]
        if cells:
            at = sum(r.get("paper") is not None and r["mean"] >= r["paper"][0] for r in cells)
            print(f"  {algo}: at or above the paper in {at} of {len(cells)}")
    rows = [c for c in reproduce.compare_rows(table, recs) if c["algo"] == "gan-mpc"]
    for base in reproduce.BASELINES:
        n = collections.Counter(c["verdict"] for c in rows if c["baseline"] == base)
        print(f"  gan-mpc vs {base}: above {n['above']}, level {n['level']}, below {n['below']}")
    labels = dict.fromkeys(c["label"] for c in rows)
    won = sum(all(c["verdict"] == "above" for c in rows if c["label"] == lab) for lab in labels)
    print(f"  rows where gan-mpc is above every baseline run: {won} of {len(labels)}")
