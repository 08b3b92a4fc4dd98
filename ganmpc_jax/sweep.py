"""A grid of runs (physics variants x hyperparameters x seeds) as ONE vmapped computation.

Only traced values can vary inside one compile: the physics keywords of the task and the
:class:`~ganmpc_jax.config.HParams` fields. Static settings (shapes, loop lengths) are fixed for a
sweep; sweep them with separate commands. Every grid point gets a run folder, laid out as a training
run's (:mod:`ganmpc_jax.runs`): ``config.json`` (its resolved settings), ``metrics.json`` (each
metric per iteration), ``checkpoints/<n_mpc>/`` (the trained state, orbax) and ``eval.json``, so
``ganmpc-jax eval`` / ``render`` and :func:`ganmpc_jax.load_policy` take it. Training and evaluation
are two compiled programs and the checkpoints are written between them: a sweep stopped during its
evaluation keeps every trained point. ``summary.json`` / ``summary.md`` list them all.

    >>> points = grid({"pole_mass": [1.0, 3.0]}, {"lr": [1e-4, 1e-3]}, seeds=2)   # 8 runs
"""

from __future__ import annotations

import datetime
import itertools
import json
import pathlib
import time

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax import config as config_lib, demos as demos_lib, envs
from ganmpc_jax.agent import make_models
from ganmpc_jax.evaluate import eval_seed, relative_reward
from ganmpc_jax.reproduce import CellProgress, train_then_evaluate
from ganmpc_jax.runs import IN_MEMORY, save_trained
from ganmpc_jax.train import demo_data

__all__ = ["IN_MEMORY", "grid", "point_hparams", "run_sweep"]


def grid(physics: dict[str, list], hparams: dict[str, list], seeds: int, first_seed: int = 0) -> list[dict]:
    """Every combination: ``[{"physics": {...}, "hparams": {...}, "seed": s}]`` (seeds innermost),
    seeds ``first_seed .. first_seed + seeds - 1`` (tune on seeds >= 100, apart from the tables' 0, 1, 2)."""
    p_keys, h_keys = sorted(physics), sorted(hparams)
    points = []
    for p_vals in itertools.product(*(physics[k] for k in p_keys)):
        for h_vals in itertools.product(*(hparams[k] for k in h_keys)):
            for s in range(first_seed, first_seed + seeds):
                points.append(dict(physics=dict(zip(p_keys, p_vals)), hparams=dict(zip(h_keys, h_vals)), seed=s))
    return points


def point_hparams(task: str, algo: str, points: list[dict], *, preset: str = "paper",
                  overrides: dict | None = None) -> list:
    """Each point's :class:`~ganmpc_jax.config.HParams`: the task's settings for the point's physics
    (with ``configs/<task>.json``'s ``ours.by_physics``), then ``overrides``, then the point's own."""
    return [config_lib.resolve(task, algo, preset, overrides, physics=p["physics"])[1].replace(**p["hparams"]).validate()
            for p in points]


def _name(point: dict) -> str:
    parts = [f"{k}{v:g}" if isinstance(v, float) else f"{k}-{v}" for k, v in point["physics"].items()]
    parts += [f"{k}{v:g}" for k, v in point["hparams"].items()]
    return "_".join(parts + [f"s{point['seed']}"])


def _rel(mean, std) -> str:
    """``mean +- std``; ``std=None``: the mean alone (one seed has no spread over seeds)."""
    if mean is None:
        return "undefined"
    return f"{mean:.3f}" if std is None else f"{mean:.3f} +- {std:.3f}"


def _point_means(records: list[dict]) -> list[dict]:
    """One row per grid point (physics x hyperparameters): its seeds' relative rewards, their mean and
    the std of the per-seed means (the tables' statistic)."""
    groups: dict[str, dict] = {}
    for r in records:
        key = json.dumps([r["physics"], r["hparams"]], sort_keys=True)
        g = groups.setdefault(key, dict(physics=r["physics"], hparams=r["hparams"], seeds=[], relative_rewards=[]))
        g["seeds"].append(r["seed"])
        g["relative_rewards"].append(r["relative_reward"])
    for g in groups.values():
        rels = g["relative_rewards"]
        known = all(x is not None for x in rels)
        g["mean"] = float(np.mean(rels)) if known else None
        g["std"] = float(np.std(rels)) if known else None
    return list(groups.values())


def _summary_md(task, algo, preset, settings, wall, records, point_means) -> str:
    fixed = ", ".join(f"{k}={v}" for k, v in settings.items()) or "none beyond the preset's"
    hp_default = "as fixed" if settings else "defaults"  # no swept hyperparameter: the preset's, plus --set
    runs = f"{len(records)} run" + ("s" if len(records) != 1 else "")
    lines = [f"# sweep: {task} {algo}, preset {preset}, {runs} in {wall:.0f}s", "",
             f"Fixed settings (`--set`): {fixed}.", "",
             "| run | physics | hyperparameters | seed | relative reward |", "|---|---|---|---:|---:|"]
    for r in records:
        lines.append(f"| {r['name']} | {r['physics'] or 'default'} | {r['hparams'] or hp_default} | {r['seed']} "
                     f"| {_rel(r['relative_reward'], r['relative_std'])} |")
    lines += ["", "Per grid point, over its seeds (mean +- std of the per-seed means):", "",
              "| physics | hyperparameters | seeds | relative reward |", "|---|---|---|---:|"]
    for g in point_means:
        lines.append(f"| {g['physics'] or 'default'} | {g['hparams'] or hp_default} | "
                     f"{', '.join(map(str, g['seeds']))} | "
                     f"{_rel(g['mean'], g['std']) if len(g['seeds']) > 1 else _rel(g['mean'], None)} |")
    return "\n".join(lines) + "\n"


def run_sweep(task: str, algo: str, points: list[dict], out: pathlib.Path, *, preset: str = "paper",
              overrides: dict | None = None, demos=None, log=lambda s: None, quiet: bool = True) -> list[dict]:
    """Trains every grid point in one compiled, vmapped call, saves each point's run folder and
    checkpoint, then evaluates them all in a second call. Unless ``quiet``, ``log`` also gets a line
    per training iteration and evaluation tenth (means over the grid points;
    :class:`ganmpc_jax.reproduce.CellProgress`).

    Args:
      demos: the demonstrations: ``None`` (the task's shipped set) or an ``.npz`` path, which the
        run folders record so that :func:`ganmpc_jax.runs.load_state` finds them again. A loaded
        :class:`~ganmpc_jax.demos.Demos` is taken as well; its folders then cannot be reloaded
        (``config.json`` says ``"demos": "in memory"``).

    Returns:
      One record per point: its physics, hyperparameters, seed, returns, relative reward.
    """
    out = pathlib.Path(out)
    cfg, _ = config_lib.resolve(task, algo, preset, overrides)  # static settings: one per sweep
    if isinstance(demos, demos_lib.Demos):
        demos_ref = IN_MEMORY
    else:
        demos_ref = None if demos is None else str(demos)
        demos = demos_lib.load(task, demos)
    data = demo_data(demos, cfg)
    models = make_models(cfg)
    hps = point_hparams(task, algo, points, preset=preset, overrides=overrides)
    hp = jax.tree.map(lambda *xs: jnp.stack([jnp.asarray(x, jnp.float32) for x in xs]), *hps)
    physics = envs.stack([envs.physics_params(task, **p["physics"]) for p in points])
    keys = jnp.stack([jax.random.PRNGKey(p["seed"]) for p in points])
    eval_keys = jnp.stack([jax.random.PRNGKey(eval_seed(p["seed"])) for p in points])
    device = str(jax.devices()[0].device_kind)
    log(f"{len(points)} run{'s' if len(points) != 1 else ''} of {task} {algo}: training in one compiled call ...")
    t0 = time.time()

    def save_points(states, metrics):  # between the two programs: each point's folder and checkpoint
        for i, p in enumerate(points):
            save_trained(out / _name(p), config=cfg, hparams=hps[i], physics=p["physics"], seed=p["seed"],
                         preset=preset, demos=demos_ref, state=jax.tree.map(lambda x: x[i], states),
                         metrics={k: np.asarray(v)[i] for k, v in metrics.items()}, train_wall_s=time.time() - t0)
        log(f"{len(points)} runs trained in {time.time() - t0:.0f}s; checkpoints saved; evaluating ...")

    progress = None if quiet else CellProgress("sweep", len(points), cfg.n_mpc, log)
    returns, metrics = train_then_evaluate(models, (True, True), progress, keys, eval_keys, hp, physics, data,
                                           on_trained=save_points)
    returns = np.asarray(returns, np.float64)
    wall = time.time() - t0
    demo = float(data.demo_return)
    date = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    records = []
    for i, p in enumerate(points):
        rel, rel_std = relative_reward(returns[i], demo)
        rec = dict(name=_name(p), physics=p["physics"], hparams=p["hparams"], seed=p["seed"],
                   mean=float(returns[i].mean()), std=float(returns[i].std()), relative_reward=rel,
                   relative_std=rel_std, returns=returns[i].tolist(), demonstrator_return=demo)
        (out / rec["name"] / "eval.json").write_text(json.dumps(dict(
            rec, date=date, sweep_wall_s=wall, checkpoint=cfg.n_mpc, eval_seed=eval_seed(p["seed"]),
            episodes=cfg.eval_episodes, length=cfg.eval_len), indent=1, sort_keys=True))
        records.append(rec)
    settings = dict(sorted((overrides or {}).items()))
    point_means = _point_means(records)
    (out / "summary.json").write_text(json.dumps(dict(task=task, algo=algo, preset=preset, settings=settings,
                                                      wall_s=wall, device=device,
                                                      date=date, runs=records, points=point_means), indent=1))
    (out / "summary.md").write_text(_summary_md(task, algo, preset, settings, wall, records, point_means))
    log(f"{len(points)} runs done in {wall:.0f}s")
    return records
