"""The paper's result tables (A.1 cartpole, A.2 pendulum, A.3 cheetah), cell by cell.

A cell is one imitator (a physics variant) x one algorithm. All training seeds of a cell train in
ONE compiled call (``jax.vmap`` over seeds of ``train``) and are evaluated in a second (``evaluate``);
training seed ``s`` is evaluated with ``PRNGKey(eval_seed(s))``, disjoint from every training key.
The imitators and the paper's numbers come from the task's ``configs/<task>.json`` (``table``).

Between the two calls each seed's trained state is saved as a run folder,
``<out>/runs/<table>/<label>_<algo>_<settings hash>/seed<k>/`` (orbax checkpoint, ``config.json``,
``metrics.json``), which ``ganmpc-jax eval`` / ``render`` take, and after the second each seed's
evaluation, named as ``ganmpc-jax eval`` names it (``eval-<n_mpc>-<eval seed>-<episodes>.json``).
Each finished cell is appended to ``<out>/<table>.json`` at once, so an interrupted table resumes
where it stopped: ``resume=True`` skips cells already recorded with the same settings, a cell cut
short in its evaluation is evaluated from its saved seeds without training again, and seeds with a
saved evaluation are not evaluated again (on a machine of several cores, ``ganmpc-jax eval
<cell folder>/seed<k>`` per core, then the same ``reproduce`` command, assembles the cell). A record::

    {variant, label, algo, observed ("full" | "partial"), mean, std (of the per-seed means),
     seed_means, returns, episode_std (mean over seeds of the per-episode std), seeds, episodes,
     length, demonstrator_return, paper: [mean, std] | null, preset, config, hparams, overrides,
     metrics_last, metrics (each per seed and iteration), wall_s, device, versions, date,
     trained_before (only when the seeds were restored, not trained: each seed's training record),
     evaluated_before (only when some seeds' evaluations were read, not run: their wall_s, device, date)}

With a ``log`` function, a cell reports from inside its compiled call: one line per training
iteration (all seeds' means of a few metrics) and per tenth of the evaluation.

``write_markdown`` and ``write_chart`` turn the records into ``<table>.md`` (ours beside the
paper's, marked where ours is below, then GAN-MPC against each baseline row by row: ``compare_rows``)
and ``<table>.png``. ``merge`` gathers cells run side by side
(one ``--out`` per core or machine) into one table file.
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import json
import pathlib
import time
from typing import Any, Callable

import jax
import numpy as np

from ganmpc_jax import config as config_lib, demos as demos_lib, envs, evaluate as evaluate_lib
from ganmpc_jax.compare import paired_verdict
from ganmpc_jax.agent import make_models
from ganmpc_jax.errors import TableError
from ganmpc_jax.evaluate import eval_seed, relative_reward
from ganmpc_jax.runs import IN_MEMORY, eval_path, load_trained, save_eval, save_trained
from ganmpc_jax.versions import versions as _versions
from ganmpc_jax.train import compiled_eval_grid, compiled_grid, compiled_train_grid, demo_data, listening

__all__ = ["ALGOS", "Cell", "cells", "label", "run_cell", "reproduce", "merge", "read_records", "write_markdown",
           "write_chart", "compare_rows"]

ALGOS = ("bc", "l2-mpc-sa", "l2-mpc-s", "gan-mpc", "gan-mpc-partial")
BASELINES = ("bc", "l2-mpc-sa", "l2-mpc-s")
GAN_ALGOS = tuple(a for a in ALGOS if a not in BASELINES)  # what compare_rows sets against them


def table_rows(task: str) -> list[dict]:
    """``[{physics, paper: {algo: [mean, std]}}]`` of the task's paper table (configs/<task>.json)."""
    return config_lib.paper_table(task)


def label(task: str, physics: dict) -> str:
    """The paper's name of an imitator: ``P3``, ``P3 C2.5 D1.5``, ``M2 F0 B1`` (``Flimp``/``Blimp`` for
    an ankle that lost its motor too, which the paper has not)."""
    if task == "pendulum":
        return f"P{physics.get('pole_mass', 1.0):g}"
    if task == "cartpole":
        return " ".join(f"{k}{physics.get(n, 1.0):g}" for k, n in (("P", "pole_mass"), ("C", "cart_mass"), ("D", "cart_size")))
    a = physics.get("broken_ankle")
    foot = {"front": "F0 B1", "back": "F1 B0", "front_limp": "Flimp B1", "back_limp": "F1 Blimp", None: "F1 B1"}[a]
    return f"M{physics.get('torso_mass', 1.0):g} {foot}"


@dataclasses.dataclass(frozen=True)
class Cell:
    task: str
    algo: str  # one of ALGOS; "gan-mpc-partial" is GAN-MPC with the partial state mask (cheetah)
    physics: tuple  # sorted (keyword, value) pairs
    paper: tuple | None

    @property
    def label(self) -> str:
        return label(self.task, dict(self.physics))

    @property
    def observed(self) -> str:
        return "partial" if self.algo == "gan-mpc-partial" else "full"

    @property
    def physics_revision(self) -> int:
        """The revision of this variant's definition (:func:`ganmpc_jax.settings.physics_revision`)."""
        return config_lib.physics_revision(self.task, dict(self.physics))


def cells(task: str, algos, variants=None) -> list[Cell]:
    """The table's cells for ``algos`` (rows in the paper's order), optionally only the rows whose
    label is in ``variants`` (e.g. ``["P1", "P3"]``)."""
    out = []
    for row in table_rows(task):
        physics = tuple(sorted(row["physics"].items()))
        if variants and label(task, row["physics"]) not in variants:
            continue
        for algo in algos:
            if algo == "gan-mpc-partial" and task != "cheetah":
                continue
            paper = row["paper"].get(algo)
            out.append(Cell(task, algo, physics, tuple(paper) if paper else None))
    return out


class CellProgress:
    """Turns a cell's progress events (:func:`ganmpc_jax.train.listening`), which arrive once per
    seed, into one log line per training iteration and per evaluation piece, written when every
    seed has reported it."""

    SHOWN = ("rollout_return", "dyn_loss", "dyn_heldout_h", "disc_accuracy", "gen_loss", "cost_alpha")

    def __init__(self, name: str, seeds: int, iterations: int, log: Callable[[str], None]):
        self.name, self.seeds, self.iterations, self.log = name, seeds, iterations, log
        self.pending: dict[tuple, list] = {}
        self.t0 = time.time()

    def __call__(self, event: str, *values) -> None:
        key = (event, int(values[0]))
        got = self.pending.setdefault(key, [])
        got.append(values)
        if len(got) < self.seeds:
            return
        del self.pending[key]
        el = time.time() - self.t0
        if event == "iteration":
            metrics = {k: float(np.mean([np.asarray(v[1][k]) for v in got])) for k in self.SHOWN if k in got[0][1]}
            text = " ".join(f"{k} {v:.4g}" for k, v in metrics.items())
            means = f"; seed means: {text}" if text else ""  # BC has no iterations' metrics to show
            self.log(f"  {self.name}: iteration {key[1]}/{self.iterations} done at {el:.0f}s{means}")
        else:
            so_far = float(np.mean([np.asarray(v[3]) for v in got]))  # each seed's episodes' mean
            self.log(f"  {self.name}: evaluation {key[1]}/{int(values[1])} steps at {el:.0f}s; "
                     f"mean return so far {so_far:.4g}")


def run_grid(models, batched: tuple[bool, bool], progress: CellProgress | None, *args):
    """``compiled_grid(models, batched)(*args)``; with a ``progress`` listener, the program built
    with progress events, run until done while it listens (cells share this)."""
    with listening(progress):  # blocks so that every event arrives while it listens
        return jax.block_until_ready(compiled_grid(models, batched, progress is not None)(*args))


def run_cell(cell: Cell, *, seeds: int, preset: str = "paper", overrides: dict | None = None,
             demos=None, log: Callable[[str], None] | None = None, runs_dir: pathlib.Path | None = None,
             demos_ref: str | None = None, progress: bool = True, eval_together: int | None = None) -> dict:
    """Trains ``seeds`` imitators of one cell in one compiled, vmapped call and evaluates them; with
    ``log``, it reports what it saved and read, and with ``progress`` too each training iteration
    and evaluation piece (:class:`CellProgress`, from host callbacks inside the compiled calls).

    With ``runs_dir``, training and evaluation are two programs and each seed's trained state is
    saved between them as a run folder, ``<runs_dir>/<label>_<algo>_<settings hash>/seed<k>/``
    (``config.json``, ``metrics.json``, ``checkpoints/<n_mpc>/``; ``demos_ref`` is the
    demonstrations' path recorded there, ``None`` for the shipped set), which ``ganmpc-jax eval``
    and ``render`` take. A cell whose seeds are all saved there with the same settings is not
    trained again: its states are restored. Each seed's evaluation is saved there too, as
    ``ganmpc-jax eval`` names it (:func:`seed_eval_path`), and a seed with one is not evaluated
    again: a cell cut short in its evaluation, or whose seeds were evaluated in other processes
    (``ganmpc-jax eval <folder>/seed<k>``, one per core), is assembled from them.

    ``eval_together``: with ``runs_dir``, how many seeds one evaluation call takes (each call's
    seeds saved as it ends, so a cell cut short in its evaluation keeps the seeds done); ``None``:
    :func:`default_eval_together` (one on a CPU, where one call of S x E episodes is no faster than S
    calls of E, all on an accelerator)."""
    cfg, hp = _resolve(cell, preset, overrides)
    data = demo_data(demos if demos is not None else demos_lib.load(cell.task), cfg)
    models = make_models(cfg)
    physics = envs.physics_params(cell.task, **dict(cell.physics))
    train_keys = jax.numpy.stack([jax.random.PRNGKey(s) for s in range(seeds)])
    eval_keys = jax.numpy.stack([jax.random.PRNGKey(eval_seed(s)) for s in range(seeds)])

    t0 = time.time()
    name = f"{cell.label} {cell.algo}"
    progress = None if log is None or not progress else CellProgress(name, seeds, cfg.n_mpc, log)
    if runs_dir is None:
        returns, metrics = run_grid(models, (False, False), progress, train_keys, eval_keys, hp, physics, data)
        return cell_record(cell, cfg, hp, returns, metrics, float(data.demo_return), time.time() - t0,
                           preset=preset, overrides=overrides)

    folders = [cell_dir(runs_dir, cell, cfg, hp) / f"seed{k}" for k in range(seeds)]
    saved = load_trained(folders, models, hp, data)
    trained_before = None
    if saved is None:
        with listening(progress):
            states, metrics = jax.block_until_ready(
                compiled_train_grid(models, (False, False), progress is not None)(train_keys, hp, physics, data))
        for k, folder in enumerate(folders):
            save_trained(folder, config=cfg, hparams=hp, physics=dict(cell.physics), seed=k, preset=preset,
                         demos=demos_ref, state=jax.tree.map(lambda x: x[k], states),
                         metrics={m: np.asarray(v)[k] for m, v in metrics.items()}, train_wall_s=time.time() - t0)
        if log is not None:
            log(f"  {name}: trained in {time.time() - t0:.0f}s; checkpoints in {folders[0].parent}")
    else:
        states, metrics, trained_before = saved
        if log is not None:
            log(f"  {name}: trained before ({folders[0].parent})")

    # Saved evaluations count only for seeds restored, not for seeds this process trained afresh.
    done = {} if saved is None else {
        k: r for k in range(seeds) if (r := read_seed_eval(folders[k], cfg, k, log)) is not None}
    todo = [k for k in range(seeds) if k not in done]
    if done and log is not None:
        log(f"  {name}: seed(s) {', '.join(map(str, sorted(done)))} evaluated before "
            f"({seed_eval_path(folders[0], cfg, 0).name} and the like); evaluating {todo or 'none'}")
    run = compiled_eval_grid(models, (False, False), progress is not None)
    done.update(evaluate_in_calls(
        todo, eval_together, lambda pick: run(eval_keys[pick], jax.tree.map(lambda x: x[pick], states), hp, physics),
        lambda k, returns, wall_s, together: write_seed_eval(folders[k], cfg, k, returns, float(data.demo_return),
                                                             wall_s=wall_s, seeds_together=together),
        progress=progress, name=name, label=lambda chunk: f"seed(s) {', '.join(map(str, chunk))}",
        log=None if log is None else (lambda s: log(f"  {name}: {s}"))))
    returns = np.stack([np.asarray(done[k]["returns"], np.float64) for k in range(seeds)])
    evaluated_before = [{key: done[k].get(key) for key in ("wall_s", "device", "date", "seeds_together")}
                        for k in range(seeds) if k not in todo]
    return cell_record(cell, cfg, hp, returns, metrics, float(data.demo_return), time.time() - t0, preset=preset,
                       overrides=overrides, trained_before=trained_before, evaluated_before=evaluated_before or None)


def evaluate_in_calls(todo: list[int], together: int | None, evaluate: Callable, save: Callable, *,
                      progress: CellProgress | None = None, name: str = "", label: Callable = str,
                      log: Callable[[str], None] | None = None) -> dict[int, dict]:
    """Evaluates the items (seeds of a cell, points of a sweep) ``todo``, ``together`` a call
    (``None``: :func:`default_eval_together`), and saves each call's items as it ends, so that a
    run cut short keeps those done; returns ``{item: save's record}``.

    ``evaluate(pick)``: the returns ``(len(pick), episodes)`` of the items ``pick`` (an index
    array), run while ``progress`` listens, its name ``name``, or ``name label(chunk)`` where a
    call takes some of the items only; ``save(item, returns, wall_s, together)``: saves one item's
    evaluation (``wall_s``: its share of a call of ``together`` items) and returns its record;
    ``log`` gets ``label(chunk) evaluated in ...`` after each call where there are several.

    Raises:
      ValueError: ``together`` below 1."""
    together = default_eval_together(len(todo)) if together is None else together
    if together < 1:
        raise ValueError(f"eval_together must be >= 1 or None, got {together}")
    done = {}
    for c in range(0, len(todo), together):
        chunk = todo[c:c + together]
        t_eval = time.time()
        if progress is not None:
            progress.seeds = len(chunk)  # the evaluation's events come once per item evaluated
            progress.name = name if len(chunk) == len(todo) else f"{name} {label(chunk)}"
        with listening(progress):
            fresh = np.asarray(jax.block_until_ready(evaluate(np.asarray(chunk))), np.float64)
        share = (time.time() - t_eval) / len(chunk)
        for i, k in enumerate(chunk):
            done[k] = save(k, fresh[i], share, len(chunk))
        if log is not None and len(chunk) < len(todo):
            log(f"{label(chunk)} evaluated in {time.time() - t_eval:.0f}s; saved")
    if progress is not None:
        progress.name = name
    return done


def saved_eval(path: pathlib.Path, expect: dict, episodes: int, what: str, *, fields: tuple = (),
               log: Callable[[str], None] | None = None) -> dict | None:
    """The evaluation record saved at ``path`` where it is the one asked for: ``expect``'s fields
    with their values, ``fields`` present, and ``episodes`` finite returns; ``None`` where there is
    no file, or where it is corrupt, partial or another evaluation (said in ``log``, naming the
    file: ``what`` says which fields differ, and the caller evaluates again)."""
    if not path.is_file():
        return None
    try:
        rec = json.loads(path.read_text())
        returns = np.asarray(rec["returns"], np.float64)
        ok = (all(rec[k] == v for k, v in expect.items()) and returns.shape == (episodes,)
              and bool(np.all(np.isfinite(returns))) and all(k in rec for k in fields))
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
        ok, why = False, f"unreadable ({e})"
    else:
        why = what
    if not ok:
        if log is not None:
            log(f"{path}: {why}; evaluated again")
        return None
    return rec


def default_eval_together(seeds: int) -> int:
    """Seeds per evaluation call when none is asked for: one on a CPU (measured on pendulum P3's
    seeds, session 16: 3 x 50 episodes in one call took 0.99x the time of 50 at a time, to the same
    returns; one at a time, a cut-short evaluation loses at most one seed), all of them on an
    accelerator, whose width the larger batch fills."""
    return 1 if jax.default_backend() == "cpu" else max(1, seeds)


def seed_eval_path(folder: pathlib.Path, cfg, seed: int) -> pathlib.Path:
    """Where a cell's seed ``seed`` keeps its evaluation: :func:`ganmpc_jax.runs.eval_path` of its
    checkpoint, evaluation key and episodes, the file ``ganmpc-jax eval <folder>`` writes, so the
    two are interchangeable."""
    return eval_path(folder, cfg.n_mpc, eval_seed(seed), cfg.eval_episodes)


def write_seed_eval(folder: pathlib.Path, cfg, seed: int, returns, demo_return: float, *, wall_s: float,
                    seeds_together: int) -> dict:
    """Saves one seed's evaluation (:func:`ganmpc_jax.runs.save_eval`, as ``ganmpc-jax eval``
    writes it) and returns it. ``wall_s``: this seed's share of an evaluation of
    ``seeds_together`` seeds in one vmapped call."""
    rec = evaluate_lib.record(returns, demo_return, seed=eval_seed(seed), length=cfg.eval_len, wall_s=wall_s)
    return save_eval(folder, dict(rec, seeds_together=int(seeds_together)), cfg.n_mpc)[1]


def read_seed_eval(folder: pathlib.Path, cfg, seed: int, log: Callable[[str], None] | None = None) -> dict | None:
    """Seed ``seed``'s saved evaluation, or ``None`` where there is none or it does not hold
    ``eval_episodes`` finite returns of ``eval_len`` steps with the seed's evaluation key (a
    corrupt or partial file is said in ``log`` and evaluated again)."""
    return saved_eval(seed_eval_path(folder, cfg, seed), dict(seed=eval_seed(seed), length=cfg.eval_len),
                      cfg.eval_episodes, "not this cell's evaluation (seed, length or episodes differ)",
                      log=None if log is None else (lambda s: log(f"  {s}")))


def cell_record(cell: Cell, cfg, hp, returns, metrics: dict, demo_return: float, wall_s: float, *,
                preset: str = "paper", overrides: dict | None = None, trained_before: list | None = None,
                evaluated_before: list | None = None) -> dict:
    """A cell's record in ``<table>.json`` from its seeds' returns ``(seeds, episodes)`` and training
    metrics ``{name: (seeds, iterations)}``; ``trained_before``: the seeds' ``trained.json``, for a
    cell this process did not train; ``evaluated_before``: the wall time, device and date of each
    seed evaluation this process did not run (its ``wall_s`` leaves them out)."""
    returns = np.asarray(returns, np.float64)  # (seeds, episodes)
    demo = float(demo_return)
    if not demo > 0:
        raise ValueError(f"the demonstrations' mean return over {cfg.eval_len} steps is {demo}: the relative "
                         "reward is undefined; use a longer eval_len or other demonstrations")
    seed_means = np.asarray([relative_reward(r, demo)[0] for r in returns])
    rec = dict(
        variant=dict(cell.physics), label=cell.label, algo=cell.algo, observed=cell.observed,
        physics_revision=cell.physics_revision,
        mean=float(seed_means.mean()), std=float(seed_means.std()), seed_means=seed_means.tolist(),
        returns=returns.tolist(), episode_std=float((returns / demo).std(axis=1).mean()), seeds=list(range(len(returns))),
        episodes=int(cfg.eval_episodes), length=int(cfg.eval_len), demonstrator_return=demo,
        paper=list(cell.paper) if cell.paper else None, preset=preset,
        config=cfg.to_dict(), hparams=hp.to_dict(),
        overrides=json.loads(json.dumps(overrides or {})),
        metrics_last={k: np.asarray(v)[:, -1].tolist() for k, v in metrics.items()},
        metrics={k: np.asarray(v).tolist() for k, v in metrics.items()},
        wall_s=float(wall_s), device=str(jax.devices()[0].device_kind), versions=_versions(),
        date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"))
    if trained_before is not None:  # this process only evaluated: the training's own record is kept beside
        rec["trained_before"] = trained_before
    if evaluated_before is not None:
        rec["evaluated_before"] = evaluated_before
    return rec


# Hyperparameters added after the first cell folders were named, with the default that keeps the
# behaviour those had: left out of the hash at that default, so the folders keep their names.
_ADDED_HPARAMS = {"alpha_lr_scale": 1.0}
_ADDED_CONFIG = {"track_target": "next_state", "gen_windows": "fixed", "dyn_ensemble": 1}  # the same for static settings


def cell_dir(runs_dir: pathlib.Path, cell: Cell, cfg, hp) -> pathlib.Path:
    """A cell's folder of trained seeds: its label, algorithm and a hash of its resolved settings
    (so a cell run with other settings never overwrites it). ``episode_batching`` is hashed as
    ``vmap`` whatever it is: it changes how episodes run, not what they compute, so saved seeds
    are evaluated whichever way this machine runs faster (and folders from before keep their names)."""
    hparams = {k: v for k, v in hp.to_dict().items() if _ADDED_HPARAMS.get(k, object()) != v}
    config = {k: v for k, v in _what_it_computes(cfg.to_dict()).items() if _ADDED_CONFIG.get(k, object()) != v}
    key = dict(config=config, hparams=hparams, physics=dict(cell.physics))
    if cell.physics_revision != 1:  # a variant whose definition changed gets new folders (first ones keep their names)
        key["physics_revision"] = cell.physics_revision
    key = json.dumps(key, sort_keys=True)
    name = f"{cell.label}_{cell.algo}_{hashlib.sha256(key.encode()).hexdigest()[:10]}".replace(" ", "_")
    return pathlib.Path(runs_dir) / name


def _what_it_computes(config: dict | None) -> dict | None:
    """A resolved config with the settings that change how it runs but not what it computes held
    fixed (``episode_batching`` as ``vmap``): cells and records compare on this."""
    return None if config is None else dict(config, episode_batching="vmap")


def _resolve(cell: Cell, preset: str, overrides: dict | None):
    """``(TrainConfig, HParams)`` of a cell (``gan-mpc-partial`` is ``gan-mpc`` with the partial mask)."""
    over = dict(overrides or {})
    algo = cell.algo
    if algo == "gan-mpc-partial":
        algo, over["state_mask"] = "gan-mpc", "partial"
    return config_lib.resolve(cell.task, algo, preset, over, physics=dict(cell.physics))


def _cell_settings(cell: Cell, preset: str, overrides: dict) -> tuple[dict, dict]:
    """The resolved ``(config, hparams)`` dicts a cell runs with, as its record stores them."""
    cfg, hp = _resolve(cell, preset, overrides)
    return cfg.to_dict(), hp.to_dict()


def _as_json(x):
    """``x`` as it reads back from a record on disk (tuples become lists)."""
    return json.loads(json.dumps(x))


def _cell_key(algo: str, variant: dict, preset: str | None, seeds: int, overrides: dict | None) -> tuple:
    """What makes a record that cell: algorithm, variant, preset, seed count and overrides."""
    return (algo, _as_json(variant), preset, seeds, _as_json(overrides or {}))


def _record_key(rec: dict) -> tuple:
    return _cell_key(rec.get("algo"), rec.get("variant"), rec.get("preset"), len(rec.get("seeds", [])),
                     rec.get("overrides"))


def _same_cell(rec: dict, cell: Cell, seeds: int, preset: str, overrides: dict) -> bool:
    return _record_key(rec) == _cell_key(cell.algo, dict(cell.physics), preset, seeds, overrides)


_CONFIG_DEFAULTS = {f.name: f.default for f in dataclasses.fields(config_lib.TrainConfig)}


def _recorded_config(rec: dict) -> dict | None:
    """A record's resolved config, a setting added to ``TrainConfig`` after the record was made
    read at its default (a new option's default keeps the behaviour the record ran with)."""
    if not isinstance(rec.get("config"), dict):
        return None
    return {**_CONFIG_DEFAULTS, **rec["config"]}


# Hyperparameters that only the MPC algorithms' training and planning read (the GAN and cost
# updates, the MPC cost's weights): a BC cell computes the same whatever they are.
_NOT_READ_BY_BC = ("lr", "r1", "polyak", "gamma", "action_weight", "alpha_lr_scale")
# Static settings a BC cell never reads either: the dynamics, N_Psi, cost, discriminator and value
# models' shapes and fits (each from its own key of init's split, so the BC fit's keys stay the
# same), the training loop BC skips, and the planner. BC reads the demonstrations (num_demos,
# traj_len), its own fit (policy_hidden, bc_epochs, batch_size, lr_bc, clip) and the evaluation.
# A changed default of one of these (say pendulum's n_dyn) leaves the task's BC cells current.
# Tested: a BC cell run with every one of these changed gives the same numbers.
_STATIC_NOT_READ_BY_BC = (
    "n_pre", "k_rollouts", "n_dyn", "dyn_ensemble", "n_mpc", "horizon", "gen_len", "dyn_hidden", "cost_hidden",
    "next_state_hidden", "disc_hidden", "activation", "ilqr_iterations", "ns_epochs", "disc_steps",
    "gen_steps", "state_mask", "cost_init_scale", "action_ref", "gen_rollout", "gen_start", "gen_windows", "disc_input",
    "gen_objective", "stage_cost", "track_target", "mpc_guess", "ilqr_cost_tol", "ilqr_line_search", "terminal_value", "value_discount",
    "value_bandwidth")


def _read_by(algo: str, settings: dict | None, not_read_by_bc: tuple[str, ...]) -> dict | None:
    """``settings`` without the keys of ``not_read_by_bc`` when ``algo`` is BC; else as they are."""
    if settings is None or algo != "bc":
        return settings
    return {k: v for k, v in settings.items() if k not in not_read_by_bc}


def _hparams_it_reads(hparams: dict | None, algo: str) -> dict | None:
    return _read_by(algo, hparams, _NOT_READ_BY_BC)


def _config_it_reads(config: dict | None, algo: str) -> dict | None:
    """What of a resolved config decides a cell's numbers (:func:`_what_it_computes`; for BC without
    the settings only the MPC algorithms read)."""
    return _read_by(algo, _what_it_computes(config), _STATIC_NOT_READ_BY_BC)


def _same_settings(rec: dict, cell: Cell, seeds: int, preset: str, overrides: dict,
                   settings: tuple[dict, dict]) -> bool:
    """The same cell run with the same resolved settings: a record made before a default or a
    task's ``ours`` settings changed does not count, so resuming reruns it (a BC cell does not
    compare the settings it never reads), nor one of a variant whose definition changed since
    (``physics_revision``)."""
    return (_same_cell(rec, cell, seeds, preset, overrides)
            and rec.get("physics_revision", 1) == cell.physics_revision
            and _as_json(_config_it_reads(_recorded_config(rec), cell.algo))
            == _as_json(_config_it_reads(settings[0], cell.algo))
            and _as_json(_hparams_it_reads(config_lib.recorded_hparams(rec.get("hparams")), cell.algo))
            == _as_json(_hparams_it_reads(settings[1], cell.algo)))


def reproduce(task: str, *, algos, seeds: int, out: pathlib.Path, preset: str = "paper",
              overrides: dict | None = None, variants=None, resume: bool = True, demos=None,
              log: Callable[[str], None] = lambda s: None, quiet: bool = True,
              eval_together: int | None = None) -> list[dict]:
    """Runs every cell of ``task``'s table not yet in ``<out>/<task>.json``; returns all records.

    ``log`` gets a line per cell; unless ``quiet``, also the cell's per-iteration progress
    (compiled with host callbacks, which JAX's persistent compilation cache does not keep).

    A cell counts as recorded only with the same resolved settings (``config`` and ``hparams``);
    a stale record of it (made with other defaults) is rerun and replaced. ``demos`` (a
    :class:`ganmpc_jax.demos.Demos`) defaults to the task's shipped set. ``eval_together``: seeds
    per evaluation call (:func:`run_cell`)."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{task}.json"
    records = read_records(task, path)
    todo = cells(task, algos, variants)
    demos_ref = None if demos is None else IN_MEMORY  # what the trained seeds' config.json records
    demos = demos if demos is not None else demos_lib.load(task)
    over = overrides or {}
    for i, cell in enumerate(todo):
        settings = _cell_settings(cell, preset, over)
        if resume and any(_same_settings(r, cell, seeds, preset, over, settings) for r in records):
            log(f"[{i + 1}/{len(todo)}] {cell.label} {cell.algo}: already recorded, skipped")
            continue
        stale = resume and any(_same_cell(r, cell, seeds, preset, over) for r in records)
        why = " (recorded with other settings: rerun)" if stale else ""
        log(f"[{i + 1}/{len(todo)}] {cell.label} {cell.algo}: {seeds} seed(s){why} ...")
        rec = run_cell(cell, seeds=seeds, preset=preset, overrides=overrides, demos=demos,
                       log=log, progress=not quiet, runs_dir=out / "runs" / task, demos_ref=demos_ref,
                       eval_together=eval_together)
        records = [r for r in records if not _same_cell(r, cell, seeds, preset, over)] + [rec]
        _write_records(path, records)
        paper = f" (paper {rec['paper'][0]:.3f})" if rec["paper"] else ""
        log(f"[{i + 1}/{len(todo)}] {cell.label} {cell.algo}: {rec['mean']:.3f} +- {rec['std']:.3f}{paper} "
            f"in {rec['wall_s']:.0f}s")
    return records


_RECORD_KEYS = ("algo", "variant", "label", "mean", "std", "seeds")


def read_records(task: str, path: pathlib.Path) -> list[dict]:
    """The records of ``task``'s table file ``path`` (``[]`` when there is none); a
    :class:`TableError` naming the file when it is corrupt, not a list of records, or holds a
    record of a row that is not in ``task``'s table."""
    path = pathlib.Path(path)
    if not path.is_file():
        return []
    try:
        records = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise TableError(f"{path}: not a readable table file ({e}); move it aside or use another --out") from None
    if not isinstance(records, list) or not all(isinstance(r, dict) and all(k in r for k in _RECORD_KEYS)
                                                for r in records):
        raise TableError(f"{path}: not a list of table records (each with {', '.join(_RECORD_KEYS)})")
    rows = {label(task, row["physics"]) for row in table_rows(task)}
    foreign = sorted({r["label"] for r in records} - rows)
    if foreign:
        raise TableError(f"{path}: records of rows {foreign}, which the {task} table does not have "
                         f"(its rows: {sorted(rows)})")
    return records


def _write_records(path: pathlib.Path, records: list[dict]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(records, indent=1))
    tmp.replace(path)  # a reader never sees half a file


def merge(task: str, out: pathlib.Path, sources, log: Callable[[str], None] = lambda s: None) -> list[dict]:
    """Gathers the cells recorded in ``<source>/<task>.json`` for each folder of ``sources`` (cells
    run side by side, one ``--out`` each) into ``<out>/<task>.json``: each replaces the record of the
    same cell (algorithm, variant, preset, seed count, overrides) where it stood, or is appended.
    Every file is read and checked before ``<out>/<task>.json`` is written (so a bad source changes
    nothing), and the run folders stay where they are. Returns all records."""
    out = pathlib.Path(out)
    path = out / f"{task}.json"
    records = read_records(task, path)
    incoming = []
    for src in sources:
        src_path = pathlib.Path(src) / f"{task}.json"
        if not src_path.is_file():
            raise TableError(f"{src_path}: no such table file to merge")
        incoming += [(src_path, r) for r in read_records(task, src_path)]
    for src_path, new in incoming:
        at = next((i for i, r in enumerate(records) if _record_key(r) == _record_key(new)), None)
        if at is None:
            records.append(new)
        else:
            records[at] = new
        log(f"{new['label']} {new['algo']}: {new['mean']:.3f} +- {new['std']:.3f} from {src_path}"
            + (" (replaced)" if at is not None else " (added)"))
    out.mkdir(parents=True, exist_ok=True)
    _write_records(path, records)
    return records


def _is_stale(rec: dict, task: str) -> bool:
    """A record whose resolved settings differ from what its cell would run with today."""
    try:
        cell = next(c for c in cells(task, [rec["algo"]]) if c.label == rec["label"])
        settings = _cell_settings(cell, rec.get("preset", "paper"), rec.get("overrides") or {})
    except (StopIteration, ValueError, KeyError):
        return True
    return not _same_settings(rec, cell, len(rec.get("seeds", [])), rec.get("preset", "paper"),
                              rec.get("overrides") or {}, settings)


def _devices_line(records: list[dict]) -> str:
    """``Device cpu, jax 0.10.2``, or, for cells from several devices, each with its jax version
    (the cells then carry their device in brackets)."""
    seen = sorted({(r.get("device", "?"), r.get("versions", {}).get("jax", "?")) for r in records})
    if len(seen) == 1:
        return f"Device {seen[0][0]}, jax {seen[0][1]}"
    return "Devices (per cell, in brackets): " + "; ".join(f"{d} with jax {v}" for d, v in seen)


def _columns(task: str, records: list[dict]) -> list[str]:
    """The algorithms a table shows, in ``ALGOS`` order: every one the paper's table has a number
    for and every one recorded (a cell without a record reads ``not run``)."""
    papers = {a for row in table_rows(task) for a, v in row["paper"].items() if v}
    return [a for a in ALGOS if a in papers or any(r["algo"] == a for r in records)]


def write_markdown(task: str, records: list[dict], path: pathlib.Path) -> str:
    """``<table>.md``: per imitator and algorithm, ours (mean +- std over seeds) | paper's; a ``*``
    marks a cell where ours is below the paper's mean, ``(old settings)`` one recorded with settings
    other than today's for that cell. Every column of the paper's table is shown, run or not. Below
    it, GAN-MPC against each baseline of its row, seed for seed (``compare_rows``)."""
    algos = _columns(task, records)
    rows, stale = [], False
    devices = sorted({r.get("device", "?") for r in records})
    tag = (lambda r: f" [{r.get('device', '?')}]") if len(devices) > 1 else (lambda r: "")
    for row in table_rows(task):
        lab = label(task, row["physics"])
        cells_ = []
        for a in algos:
            rec = next((r for r in records if r["label"] == lab and r["algo"] == a), None)
            paper = row["paper"].get(a)
            ref = f" \\| {paper[0]:.3f}" if paper else ""
            if rec is None:
                cells_.append(f"not run{ref}")
                continue
            mark = "*" if paper and rec["mean"] < paper[0] else ""
            if _is_stale(rec, task):
                mark += " (old settings)"
                stale = True
            cells_.append(f"{rec['mean']:.3f} +- {rec['std']:.3f}{mark}{tag(rec)}{ref}")
        rows.append(f"| {lab} | " + " | ".join(cells_) + " |")
    any_rec = records[0] if records else {}
    head = (f"# {task}: relative reward, ours (mean +- std over {len(any_rec.get('seeds', []))} training seeds, "
            f"{any_rec.get('episodes', '?')} evaluation episodes each) \\| the paper's\n\n"
            f"`*` ours below the paper's mean. {_devices_line(records)}, preset {any_rec.get('preset', '?')}.\n\n")
    note = config_lib.paper_table_note(task)
    if note:
        head += f"{note}\n\n"
    sets = sorted({json.dumps(r.get("overrides") or {}, sort_keys=True) for r in records} - {"{}"})
    if sets:
        head += ("Settings changed from the task's defaults (`--set` / `--eval-episodes`): "
                 + "; ".join(", ".join(f"{k}={v}" for k, v in json.loads(x).items()) for x in sets) + ".\n\n")
    if stale:
        head += ("`(old settings)`: made with settings other than today's defaults for that cell (a default or "
                 "the task's `ours` settings changed since); `ganmpc-jax reproduce` without `--no-resume` reruns it.\n\n")
    text = head + "| imitator | " + " | ".join(algos) + " |\n|---|" + "---|" * len(algos) + "\n" + "\n".join(rows) + "\n"
    text += _comparison_markdown(task, records)
    pathlib.Path(path).write_text(text)
    return text


def compare_rows(task: str, records: list[dict]) -> list[dict[str, Any]]:
    """GAN-MPC (and, on the cheetah, its partially observed column) against each baseline of the same
    row, seed for seed: training seed ``s`` trains every algorithm of a table from the same key, so
    the difference of the two seed means is paired. One entry per (row, GAN algorithm, baseline)
    where both were run: ``{label, algo, baseline, diff (mean of the per-seed differences), diffs,
    above (how many seeds GAN's is higher), n, verdict, devices_differ}``. ``verdict`` is ``above`` (``below``) when
    GAN's mean is higher (lower) at every seed and the mean difference exceeds the per-seed
    differences' std (ddof 0) -- the rule this project sets before adopting an option,
    :func:`ganmpc_jax.compare.paired_verdict` -- ``level``
    otherwise, ``unpaired`` when the two cells' seeds differ (then ``diff`` is of the means), and ``not
    finite`` when a seed mean of either is NaN or infinite (``nonfinite_seeds`` names them; no verdict).
    ``devices_differ``: the two cells were run on different devices (the same key then gives
    different numerics, so the pairing is looser)."""
    out = []
    for row in table_rows(task):
        lab = label(task, row["physics"])
        here = {r["algo"]: r for r in records if r["label"] == lab}
        for algo in GAN_ALGOS:
            for base in BASELINES:
                if algo not in here or base not in here:
                    continue
                g, b = here[algo], here[base]
                row = dict(label=lab, algo=algo, baseline=base, devices_differ=g.get("device") != b.get("device"))
                if list(g["seeds"]) != list(b["seeds"]):
                    out.append(dict(row, diff=g["mean"] - b["mean"], diffs=None, above=None, n=None, verdict="unpaired"))
                    continue
                d = np.asarray(g["seed_means"], float) - np.asarray(b["seed_means"], float)
                if not np.all(np.isfinite(d)):  # a seed that diverged: no verdict, said as such
                    bad = [int(s) for s, x in zip(g["seeds"], d) if not np.isfinite(x)]
                    out.append(dict(row, diff=float("nan"), diffs=d.tolist(), above=None, n=int(d.size),
                                    verdict="not finite", nonfinite_seeds=bad))
                    continue
                v = paired_verdict(d)
                out.append(dict(row, diff=v["diff"], diffs=d.tolist(), above=v["above"], n=v["n"], verdict=v["verdict"]))
    return out


def _signed(x: float) -> str:
    """``+0.013``; a difference that three decimals would show as 0 keeps its size (``-4.2e-05``)."""
    return f"{x:+.3f}" if abs(x) >= 5e-4 or x == 0 else f"{x:+.1e}"


def _comparison_markdown(task: str, records: list[dict]) -> str:
    """The ``compare_rows`` section of ``<table>.md`` (empty where no row has GAN-MPC and a baseline)."""
    found = compare_rows(task, records)
    if not found:
        return ""
    bases = [b for b in BASELINES if any(c["baseline"] == b for c in found)]
    lines = []
    for lab in dict.fromkeys(c["label"] for c in found):
        for algo in dict.fromkeys(c["algo"] for c in found if c["label"] == lab):
            by = {c["baseline"]: c for c in found if c["label"] == lab and c["algo"] == algo}
            cells_ = []
            for b in bases:
                c = by.get(b)
                if c is None:
                    cells_.append("not run")
                elif c["verdict"] == "unpaired":
                    cells_.append(f"{_signed(c['diff'])}, seeds differ")
                elif c["verdict"] == "not finite":
                    cells_.append("no verdict: seed " + ", ".join(map(str, c["nonfinite_seeds"])) + " not finite")
                else:
                    cells_.append(f"{_signed(c['diff'])} ({c['above']}/{c['n']}): {c['verdict']}"
                                  + (" [devices differ]" if c["devices_differ"] else ""))
            lines.append(f"| {lab} | {algo} | " + " | ".join(cells_) + " |")
    gan = [c for c in found if c["algo"] == "gan-mpc"]
    gan_rows = list(dict.fromkeys(c["label"] for c in gan))
    rows_all = [lab for lab in gan_rows if all(c["verdict"] == "above" for c in gan if c["label"] == lab)]
    return ("\n## GAN-MPC against each baseline, row by row\n\n"
            "GAN-MPC's seed mean minus the baseline's, averaged over the training seeds (each seed trains every "
            "algorithm from the same key), and at how many seeds GAN-MPC's is higher. `above` / `below`: at every "
            "seed and by more than the per-seed differences' std; `level` otherwise; `[devices differ]`: the two "
            "cells ran on different devices. "
            f"GAN-MPC is above every baseline run in {len(rows_all)} of the {len(gan_rows)} rows where it and a "
            "baseline were run.\n\n"
            "| imitator | algorithm | " + " | ".join(f"vs {b}" for b in bases) + " |\n|---|---|"
            + "---|" * len(bases) + "\n" + "\n".join(lines) + "\n")


def write_chart(task: str, records: list[dict], path: pathlib.Path) -> None:
    """``<table>.png``: bars per imitator and algorithm, ours (solid, whiskers = std over seeds; none
    where not run) next to the paper's (hatched)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    algos = _columns(task, records)
    labels = [label(task, row["physics"]) for row in table_rows(task)]
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(labels) * max(1, len(algos)) / 2), 4))
    width = 0.8 / max(1, 2 * len(algos))
    for j, a in enumerate(algos):
        ours = [next((r for r in records if r["label"] == lab and r["algo"] == a), None) for lab in labels]
        paper = [row["paper"].get(a) for row in table_rows(task)]
        x = np.arange(len(labels)) + (2 * j) * width
        ax.bar(x, [r["mean"] if r else 0 for r in ours], width, yerr=[r["std"] if r else 0 for r in ours],
               label=f"{a} (ours)", color=f"C{j}")
        ax.bar(x + width, [p[0] if p else 0 for p in paper], width, yerr=[p[1] if p else 0 for p in paper],
               label=f"{a} (paper)", color=f"C{j}", alpha=0.4, hatch="//")
    ax.set_xticks(np.arange(len(labels)) + width * (len(algos) - 0.5), labels)
    ax.set_ylabel("relative reward")
    ax.set_title(f"{task}: ours vs the paper")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def summary_rows(records: list[dict]) -> list[dict[str, Any]]:
    return [dict(label=r["label"], algo=r["algo"], mean=r["mean"], std=r["std"], paper=r["paper"]) for r in records]
