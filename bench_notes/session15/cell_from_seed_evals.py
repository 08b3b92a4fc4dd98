"""One table cell's record from its saved seeds evaluated one process each (`ganmpc-jax eval
SEED_DIR --seed 1000000+k`, the key the cell itself would use for seed k: the same episodes), for a
cell whose evaluation cannot finish in one process in the time left. Checks that the folder is the
cell's own (its settings hash) and that each evaluation used the cell's key and episode count; the
record notes the per-seed files and sums their wall times. Then merge it with
`bench_notes/session14/merge_cells.py TABLE results OUT`.

    python bench_notes/session15/cell_from_seed_evals.py pendulum P2 /tmp/s15/cells/p2/runs/pendulum OUT
"""

import json
import pathlib
import sys

from ganmpc_jax import reproduce
from ganmpc_jax.evaluate import eval_seed
from ganmpc_jax.runs import read_config


def main(table, label, runs_dir, out, seeds=3):
    cell = next(c for c in reproduce.cells(table, ["gan-mpc"]) if c.label == label)
    cfg, hp = reproduce._resolve(cell, "paper", {})
    folder = reproduce.cell_dir(pathlib.Path(runs_dir), cell, cfg, hp)
    returns, metrics, trained, files, wall, demo = [], [], [], [], 0.0, None
    for k in range(int(seeds)):
        seed_dir = folder / f"seed{k}"
        saved = read_config(seed_dir)
        if saved["seed"] != k:
            raise SystemExit(f"{seed_dir}: seed {saved['seed']}, expected {k}")
        path = seed_dir / f"eval-{cfg.n_mpc}-{eval_seed(k)}-{cfg.eval_episodes}.json"
        ev = json.loads(path.read_text())
        if ev["seed"] != eval_seed(k) or ev["episodes"] != cfg.eval_episodes or ev["length"] != cfg.eval_len:
            raise SystemExit(f"{path}: not the cell's evaluation of seed {k}")
        returns.append(ev["returns"])
        wall += ev["wall_s"]
        demo = ev["demonstrator_return"]
        metrics.append(json.loads((seed_dir / "metrics.json").read_text()))
        trained.append(json.loads((seed_dir / "trained.json").read_text()))
        files.append(str(path))
    stacked = {m: [x[m] for x in metrics] for m in metrics[0]}
    rec = reproduce.cell_record(cell, cfg, hp, returns, stacked, demo, wall, trained_before=trained)
    rec["evaluated_per_seed"] = files  # wall_s: the per-seed evaluations' wall times, summed
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{table}.json").write_text(json.dumps([rec], indent=1))
    print(f"{label}: {rec['mean']:.3f} +- {rec['std']:.3f} (seeds {[round(x, 3) for x in rec['seed_means']]})")


if __name__ == "__main__":
    main(*sys.argv[1:])
