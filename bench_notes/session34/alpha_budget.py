"""How far the cost's mixing weight could move, and how far it did, in every GAN-MPC run whose
per-iteration metrics are committed under bench_notes/ (``metrics.json`` beside a ``config.json``).

The weight is ``a = sigmoid(alpha_logit)``. Per iteration the generator takes ``gen_steps`` Adam
steps of ``lr`` (each moves a parameter by about ``lr``), and Polyak keeps ``polyak`` of the old
parameters, so the logit can move about ``gen_steps * lr * (1 - polyak)`` an iteration: 0.001 with
the defaults, 0.02 over a 20-iteration cheetah run, i.e. ``a`` within 0.5 +- 0.005. This prints,
per run, the logit's end value and its largest step against that cap, and per task how often the
step went down (towards the engineered distance) and how close to the cap it came.

Usage: python bench_notes/session34/alpha_budget.py   (reads files only; no JAX)
"""

import glob
import json
import math
import pathlib
import statistics

root = pathlib.Path(__file__).resolve().parents[1]
runs = []
for f in sorted(glob.glob(str(root / "**" / "metrics.json"), recursive=True)):
    f = pathlib.Path(f)
    cfg_file = f.with_name("config.json")
    if not cfg_file.is_file():
        continue
    cfg, metrics = json.loads(cfg_file.read_text()), json.loads(f.read_text())
    if cfg["config"]["algo"] != "gan-mpc" or "cost_alpha" not in metrics:
        continue
    hp = cfg["hparams"]
    cap = cfg["config"]["gen_steps"] * hp["lr"] * (1 - hp["polyak"])
    logits = [math.log(a / (1 - a)) for a in metrics["cost_alpha"]]
    steps = [b - a for a, b in zip([0.0] + logits, logits)]
    runs.append(dict(run=str(f.parent.relative_to(root)), task=cfg["config"]["task"], polyak=hp["polyak"],
                     lr=hp["lr"], cap=cap, iterations=len(logits), logit_end=logits[-1],
                     alpha_end=metrics["cost_alpha"][-1], largest_step=max(map(abs, steps)), steps=steps))

print(f"{len(runs)} GAN-MPC runs with per-iteration metrics")
for r in runs:
    print(f"{r['task']:9s} polyak {r['polyak']:<4g} lr {r['lr']:<6g} cap/it {r['cap']:.4f}  a_end {r['alpha_end']:.4f}  "
          f"logit_end {r['logit_end']:+.4f} (cap x iterations {r['cap'] * r['iterations']:.3f})  "
          f"largest step {r['largest_step']:.4f}  {r['run']}")
print()
for task in sorted({r["task"] for r in runs}):
    for polyak in sorted({r["polyak"] for r in runs if r["task"] == task}):
        # (session 7's lr 1e-9 runs, the GAN frozen on purpose, are left out of the summary)
        rs = [r for r in runs if r["task"] == task and r["polyak"] == polyak and r["lr"] >= 1e-6]
        if not rs:
            continue
        steps = [s for r in rs for s in r["steps"]]
        ratio = [abs(s) / r["cap"] for r in rs for s in r["steps"]]
        print(f"{task} polyak {polyak:g}: {len(rs)} runs, {len(steps)} iterations; steps down {sum(s < 0 for s in steps)}"
              f"/{len(steps)}; |step| / cap median {statistics.median(ratio):.2f}, max {max(ratio):.2f}; "
              f"a at the end {min(r['alpha_end'] for r in rs):.4f}-{max(r['alpha_end'] for r in rs):.4f}; "
              f"|logit| at the end mean {statistics.mean(abs(r['logit_end']) for r in rs):.4f}")
