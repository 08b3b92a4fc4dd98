"""Seed-for-seed comparisons: the rule this project sets before adopting an option, in one place.

A training seed ``s`` gives every algorithm and every hyperparameter its run from the same key, so
two runs at one seed are paired and their difference is the measure. :func:`paired_verdict` is the
rule: ``above`` when the arm is higher at every seed and the mean difference exceeds the per-seed
differences' std (ddof 0), ``below`` the mirror, ``level`` otherwise. The tables' row comparison
(:func:`ganmpc_jax.reproduce.compare_rows`) and :func:`compare_sweeps` (``ganmpc-jax compare``, two
or more sweep folders, e.g. a tuning arm against its baseline) both use it.

    >>> paired_verdict([0.02, 0.03, 0.025])["verdict"]
    'above'

Reads JSON only (no JAX), so it is cheap to import.
"""

from __future__ import annotations

import json
import pathlib
from typing import Any, Sequence

import numpy as np

from ganmpc_jax.errors import RunError

__all__ = ["compare_markdown", "compare_sweeps", "paired_verdict"]


def paired_verdict(diffs: Sequence[float]) -> dict[str, Any]:
    """``{diff (mean), spread (std, ddof 0), above (seeds higher), n, verdict}`` of per-seed differences."""
    d = np.asarray(diffs, float)
    if d.ndim != 1 or d.size == 0 or not np.all(np.isfinite(d)):
        raise ValueError(f"paired_verdict: expected a non-empty list of finite differences, got {list(diffs)!r}")
    mean, spread, above = float(d.mean()), float(d.std()), int((d > 0).sum())
    if above == d.size and mean > spread:
        verdict = "above"
    elif np.all(d < 0) and -mean > spread:
        verdict = "below"
    else:
        verdict = "level"
    return dict(diff=mean, spread=spread, above=above, n=int(d.size), verdict=verdict)


def _summary(folder: pathlib.Path) -> dict:
    path = pathlib.Path(folder) / "summary.json"
    if not path.is_file():
        raise RunError(f"{folder}: not a finished sweep (no summary.json); a sweep cut short: run it again "
                       "with --resume first")
    try:
        s = json.loads(path.read_text())
        runs = s["runs"]
        for r in runs:
            r["physics"], r["hparams"], r["seed"], r["relative_reward"]  # noqa: B018 (the fields used)
    except (ValueError, KeyError, TypeError) as e:
        raise RunError(f"{path}: not a sweep summary ({type(e).__name__}: {e})") from None
    return s


def _key(d: dict) -> str:
    return json.dumps(d, sort_keys=True)


def compare_sweeps(base: pathlib.Path, arms: Sequence[pathlib.Path]) -> list[dict[str, Any]]:
    """Each grid point of each arm sweep against the base sweep's point of the same physics, paired on
    the seeds both ran.

    The base must hold one hyperparameter point per physics variant (its reference); an arm may hold
    several (each is compared). One entry per (arm, physics, hyperparameters): ``{arm, physics,
    hparams, settings (the arm's --set), seeds, base (per-seed relative rewards), values (the arm's),
    diffs, devices_differ}`` plus :func:`paired_verdict`'s fields. Raises :class:`RunError` naming the
    folder for a missing or corrupt summary, another task, or no seed in common.
    """
    b = _summary(base)
    ref: dict[str, dict[int, float]] = {}
    hp_of: dict[str, str] = {}
    for r in b["runs"]:
        k = _key(r["physics"])
        if hp_of.setdefault(k, _key(r["hparams"])) != _key(r["hparams"]):
            raise RunError(f"{base}: the base holds several hyperparameter points at physics {r['physics']}; "
                           "compare against a sweep of one")
        ref.setdefault(k, {})[int(r["seed"])] = r["relative_reward"]
    out = []
    for arm in arms:
        a = _summary(arm)
        if a.get("task") != b.get("task"):
            raise RunError(f"{arm}: a {a.get('task')} sweep; the base {base} is {b.get('task')}")
        groups: dict[tuple[str, str], dict] = {}
        for r in a["runs"]:
            g = groups.setdefault((_key(r["physics"]), _key(r["hparams"])),
                                  dict(physics=r["physics"], hparams=r["hparams"], runs={}))
            g["runs"][int(r["seed"])] = r["relative_reward"]
        for (pk, _), g in groups.items():
            seeds = sorted(s for s in g["runs"] if s in ref.get(pk, {})
                           and g["runs"][s] is not None and ref[pk][s] is not None)
            if not seeds:
                raise RunError(f"{arm}: no seed in common with {base} at physics {g['physics']} (arm seeds "
                               f"{sorted(g['runs'])}, base seeds {sorted(ref.get(pk, {}))})")
            base_v = [ref[pk][s] for s in seeds]
            arm_v = [g["runs"][s] for s in seeds]
            diffs = [x - y for x, y in zip(arm_v, base_v)]
            out.append(dict(arm=str(arm), physics=g["physics"], hparams=g["hparams"], settings=a.get("settings", {}),
                            algo=a.get("algo"), seeds=seeds, base=base_v, values=arm_v, diffs=diffs,
                            devices_differ=a.get("device") != b.get("device"), **paired_verdict(diffs)))
    return out


def compare_markdown(base: pathlib.Path, found: list[dict[str, Any]]) -> str:
    """A table of :func:`compare_sweeps`'s entries, one row per arm point."""
    b = _summary(base)
    fixed = ", ".join(f"{k}={v}" for k, v in b.get("settings", {}).items()) or "none"
    lines = [f"# against {base} ({b.get('task')} {b.get('algo')}, fixed settings: {fixed}), seed for seed", "",
             "Per-seed relative rewards, arm minus base; `above` / `below`: at every seed and by more than the "
             "differences' std, `level` otherwise.", "",
             "| arm | algo | settings | physics | hyperparameters | seeds | base | arm | difference | higher | verdict |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in found:
        settings = ", ".join(f"{k}={v}" for k, v in c["settings"].items()) or "none"
        fmt = lambda xs: " / ".join(f"{x:.3f}" for x in xs)  # noqa: E731
        lines.append(f"| {c['arm']} | {c['algo']} | {settings} | {c['physics'] or 'default'} | "
                     f"{c['hparams'] or 'as fixed'} | {', '.join(map(str, c['seeds']))} | {fmt(c['base'])} | "
                     f"{fmt(c['values'])} | {c['diff']:+.3f} +- {c['spread']:.3f} | {c['above']}/{c['n']} | "
                     f"{c['verdict']}{' [devices differ]' if c['devices_differ'] else ''} |")
    return "\n".join(lines) + "\n"
