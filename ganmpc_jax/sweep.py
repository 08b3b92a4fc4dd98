"""A grid of runs (physics variants x hyperparameters x seeds) as ONE vmapped computation.

Only traced values can vary inside one compile: the physics keywords of the task and the
:class:`~ganmpc_jax.config.HParams` fields. Static settings (shapes, loop lengths) are fixed for a
sweep; sweep them with separate commands. Every grid point gets a run folder, laid out as a training
run's (:mod:`ganmpc_jax.runs`): ``config.json`` (its resolved settings), ``metrics.json`` (each
metric per iteration), ``checkpoints/<n_mpc>/`` (the trained state, orbax) and ``eval.json``, so
``ganmpc-jax eval`` / ``render`` and :func:`ganmpc_jax.load_policy` take it. Training and evaluation
are two compiled programs and the checkpoints are written between them; the evaluation goes a
point a call on a CPU (all at once on an accelerator), each point's ``eval.json`` saved as its call
ends. The training is one call for all points unless ``train_together`` splits it (each call's
points saved as it ends). A sweep stopped keeps every point trained and every point evaluated, and
``resume=True`` (``ganmpc-jax sweep --resume``) restores them, trains the points not yet trained
and evaluates the rest. ``summary.json`` / ``summary.md`` list them all.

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
from ganmpc_jax.evaluate import eval_seed, record as eval_record
from ganmpc_jax.errors import RunError
from ganmpc_jax.reproduce import CellProgress, _what_it_computes, evaluate_in_calls, saved_eval
from ganmpc_jax.runs import IN_MEMORY, load_trained, physics_differ, save_trained
from ganmpc_jax.train import compiled_eval_grid, compiled_train_grid, demo_data, listening

__all__ = ["IN_MEMORY", "grid", "point_hparams", "run_sweep", "trained_points"]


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


_RECORD = ("name", "physics", "hparams", "seed", "mean", "std", "relative_reward", "relative_std", "returns",
           "demonstrator_return")  # a point's record in summary.json and the return value; eval.json adds more


def _saved_eval(folder: pathlib.Path, point: dict, cfg, log) -> dict | None:
    """A restored point's ``eval.json``, or ``None`` where there is none or it is not this sweep's
    evaluation of the point (its checkpoint, evaluation key, episodes and length; finite returns);
    a corrupt or partial file is said in ``log`` and the point evaluated again."""
    return saved_eval(folder / "eval.json", dict(checkpoint=cfg.n_mpc, eval_seed=eval_seed(point["seed"]),
                                                  episodes=cfg.eval_episodes, length=cfg.eval_len),
                      cfg.eval_episodes, "not this sweep's evaluation (checkpoint, key, episodes or length differ)",
                      fields=_RECORD, log=log)


def trained_points(out: pathlib.Path, points: list[dict], *, config: dict, hparams: list[dict], preset: str,
                   demos: str | None) -> list[int]:
    """The indices of the points of this sweep that ``out`` holds trained (each folder's
    ``trained.json``, which :func:`~ganmpc_jax.runs.save_trained` writes last) with these settings,
    in order (empty where none is); one :class:`~ganmpc_jax.errors.RunError` naming the folder where
    a point was trained with other settings (``config``, ``hparams``: as ``config.json`` records
    them), so that nothing saved is overwritten or mixed into another sweep. A point whose folder
    has no ``trained.json`` (a training call cut short) is not trained."""
    folders = [pathlib.Path(out) / _name(p) for p in points]
    done = [i for i, f in enumerate(folders) if (f / "trained.json").is_file()]
    for i in done:
        f, p, hp = folders[i], points[i], hparams[i]
        try:
            old = json.loads((f / "config.json").read_text())
            if not isinstance(old, dict):
                raise ValueError(f"a JSON {type(old).__name__}, not an object")
        except (OSError, ValueError) as e:
            raise RunError(f"{f}/config.json: not a readable run config ({e})") from None
        old["config"] = _what_it_computes(old.get("config"))  # how episodes are batched may change on resuming
        if isinstance(old.get("hparams"), dict):  # a field added since is read at its default
            old["hparams"] = config_lib.recorded_hparams(old["hparams"])
        new = dict(config=_what_it_computes(config), hparams=hp, seed=p["seed"], preset=preset, demos=demos)
        diff = [k for k, v in new.items() if old.get(k) != json.loads(json.dumps(v))]
        # the physics as they simulate today: a keyword's value may be renamed since
        if "config" not in diff and physics_differ(old, p["physics"], f / "config.json") is not None:
            diff.append("physics")
        if diff:
            raise RunError(f"{f}: trained with other settings than this sweep's ({', '.join(diff)} differ); "
                           "choose another --out")
    return done


def run_sweep(task: str, algo: str, points: list[dict], out: pathlib.Path, *, preset: str = "paper",
              overrides: dict | None = None, demos=None, log=lambda s: None, quiet: bool = True,
              resume: bool = False, eval_together: int | None = None,
              train_together: int | None = None) -> list[dict]:
    """Trains the grid points in compiled, vmapped calls (one for all unless ``train_together``),
    saving each call's points' run folders and checkpoints as it ends, then evaluates them,
    ``eval_together`` points a call, each call's points saving their ``eval.json`` as it ends.
    Unless ``quiet``, ``log`` also gets a line per training iteration and evaluation tenth (means
    over the points of the call; :class:`ganmpc_jax.reproduce.CellProgress`).

    ``resume``: restore the points that ``out`` holds trained with these settings (a sweep cut short),
    train the others, keep the evaluations saved of the points restored (a point's ``eval.json`` with
    this sweep's checkpoint, key, episodes and length) and evaluate the rest (:func:`trained_points`;
    the same returns as an uncut sweep, up to rounding); where it holds none, train as without it.

    ``train_together``: points per training call (``None``: all in one, the fastest where they fit);
    a smaller number keeps the points of each finished call when a sweep is cut short in training
    (e.g. by a time limit), so that ``resume`` continues from them.

    ``eval_together``: points per evaluation call; ``None``:
    :func:`ganmpc_jax.reproduce.default_eval_together` (one on a CPU, where it is as fast and a
    cut-short evaluation loses at most one point; all on an accelerator).

    Args:
      demos: the demonstrations: ``None`` (the task's shipped set) or an ``.npz`` path, which the
        run folders record so that :func:`ganmpc_jax.runs.load_state` finds them again. A loaded
        :class:`~ganmpc_jax.demos.Demos` is taken as well; its folders then cannot be reloaded
        (``config.json`` says ``"demos": "in memory"``).

    Returns:
      One record per point: its physics, hyperparameters, seed, returns, relative reward.

    Raises:
      ValueError: ``train_together`` below 1.
    """
    if train_together is not None and train_together < 1:
        raise ValueError(f"train_together must be >= 1 or None, got {train_together}")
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
    restored = trained_points(out, points, config=cfg.to_dict(), hparams=[h.to_dict() for h in hps],
                              preset=preset, demos=demos_ref) if resume else []
    fresh = [i for i in range(len(points)) if i not in restored]
    together = max(1, len(fresh) if train_together is None else min(train_together, len(fresh)))
    calls = -(-len(fresh) // together) if fresh else 0
    runs = f"{len(points)} run{'s' if len(points) != 1 else ''} of {task} {algo}"
    in_calls = ("one compiled call" if calls == 1
                else f"{calls} compiled calls of up to {together} point{'s' if together != 1 else ''}")
    if not fresh:
        log(f"{runs}: trained before ({out}); restoring them ...")
    elif restored:
        log(f"{runs}: {len(restored)} trained before ({out}), restored; "
            f"training the other {len(fresh)} in {in_calls} ...")
    else:
        log(f"{runs}: training in {in_calls} ...")
    t0 = time.time()
    take = lambda tree, pick: jax.tree.map(lambda x: x[pick], tree)  # noqa: E731
    progress = None if quiet else CellProgress("sweep", len(points), cfg.n_mpc, log)
    per_point: dict[int, object] = {}  # index -> its trained state, unbatched
    for c in range(0, len(fresh), together):  # each call's points saved as it ends
        chunk = fresh[c:c + together]
        pick = np.asarray(chunk)
        t_call = time.time()
        if progress is not None:
            progress.seeds = len(chunk)  # the training's events come once per point of the call
            progress.name = ("sweep" if len(chunk) == len(points)
                             else "sweep " + ", ".join(_name(points[i]) for i in chunk))
        with listening(progress):
            states, metrics = jax.block_until_ready(compiled_train_grid(models, (True, True), progress is not None)(
                keys[pick], take(hp, pick), take(physics, pick), data))
        for j, i in enumerate(chunk):
            p = points[i]
            state_i, metrics_i = take(states, j), {k: np.asarray(v)[j] for k, v in metrics.items()}
            save_trained(out / _name(p), config=cfg, hparams=hps[i], physics=p["physics"], seed=p["seed"],
                         preset=preset, demos=demos_ref, state=state_i, metrics=metrics_i,
                         train_wall_s=time.time() - t_call)
            per_point[i] = state_i
        what = f"{len(chunk)} runs" if len(chunk) == len(points) else ", ".join(_name(points[i]) for i in chunk)
        log(f"{what} trained in {time.time() - t_call:.0f}s; checkpoints saved"
            + ("; evaluating ..." if c + together >= len(fresh) else ""))
    if restored:
        states, _, _ = load_trained([out / _name(points[i]) for i in restored], models, hps[0], data)
        for j, i in enumerate(restored):
            per_point[i] = take(states, j)
    states = jax.tree.map(lambda *xs: jnp.stack(xs), *[per_point[i] for i in range(len(points))])

    demo = float(data.demo_return)
    # Saved evaluations count only for points restored, not for points this process trained afresh.
    done = {i: r for i in restored if (r := _saved_eval(out / _name(points[i]), points[i], cfg, log))}
    todo = [i for i in range(len(points)) if i not in done]
    if done:
        log(f"{len(done)} point(s) evaluated before (their eval.json); evaluating {len(todo)}")
    run = compiled_eval_grid(models, (True, True), progress is not None)

    def save(i, returns, wall_s, together):  # a point's eval.json, as its call ends
        p = points[i]
        ev = eval_record(returns, demo, seed=eval_seed(p["seed"]), length=cfg.eval_len, wall_s=wall_s)
        rec = dict(name=_name(p), physics=p["physics"], hparams=p["hparams"], seed=p["seed"],
                   **{k: ev[k] for k in ("mean", "std", "relative_reward", "relative_std", "returns",
                                         "demonstrator_return")})  # seed: the training seed (ev's is the eval key)
        date = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
        (out / rec["name"] / "eval.json").write_text(json.dumps(dict(
            rec, date=date, eval_wall_s=wall_s, points_together=together, checkpoint=cfg.n_mpc,
            eval_seed=eval_seed(p["seed"]), episodes=cfg.eval_episodes, length=cfg.eval_len),
            indent=1, sort_keys=True))
        return rec

    done.update(evaluate_in_calls(
        todo, eval_together,
        lambda pick: run(eval_keys[pick], take(states, pick), take(hp, pick), take(physics, pick)), save,
        progress=progress, name="sweep", label=lambda chunk: ", ".join(_name(points[i]) for i in chunk), log=log))
    records = [{k: done[i][k] for k in _RECORD} for i in range(len(points))]
    wall = time.time() - t0
    date = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    settings = dict(sorted((overrides or {}).items()))
    point_means = _point_means(records)
    (out / "summary.json").write_text(json.dumps(dict(task=task, algo=algo, preset=preset, settings=settings,
                                                      wall_s=wall, device=device, trained_before=len(restored) == len(points),
                                                      points_trained_before=sorted(_name(points[i]) for i in restored),
                                                      evaluated_before=sorted(_name(points[i]) for i in done
                                                                              if i not in todo),
                                                      date=date, runs=records, points=point_means), indent=1))
    (out / "summary.md").write_text(_summary_md(task, algo, preset, settings, wall, records, point_means))
    log(f"{len(points)} runs done in {wall:.0f}s")
    return records
