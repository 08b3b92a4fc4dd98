"""``ganmpc-jax``: train imitators, evaluate runs, train demonstrators, record demonstrations.

The only module that parses argv, prints, sets ``jax.config`` or writes files. Bad input gives one
line on stderr and exit code 2; nothing already saved is overwritten without ``--resume``.

Examples::

    ganmpc-jax train --task pendulum --pole-mass 3
    ganmpc-jax train --task cheetah --torso-mass 2 --broken-ankle front --algo l2-mpc-s
    ganmpc-jax train --task pendulum --preset smoke --out /tmp/run
    ganmpc-jax eval runs/pendulum_gan-mpc_pole_mass3_s0
    ganmpc-jax expert --task pendulum --out experts/pendulum
    ganmpc-jax demos --task pendulum --expert experts/pendulum --episodes 50
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import functools
import json
import math
import os
import pathlib
import sys
import time


@functools.lru_cache(maxsize=1)
def _physics_flags() -> dict[str, tuple[tuple | None, tuple[str, ...]]]:
    """keyword -> (allowed values or None for a multiplier, the tasks that have it), from the tasks'
    ``configs/<task>.json`` declarations (JAX-free)."""
    from ganmpc_jax.settings import TASKS, physics_spec

    flags: dict[str, tuple[tuple | None, tuple[str, ...]]] = {}
    for task in TASKS:
        for name, allowed in physics_spec(task).items():
            flags[name] = (allowed, flags.get(name, (allowed, ()))[1] + (task,))
    return flags


class CliError(Exception):
    """A user error: printed as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage block
        raise CliError(f"{self.prog}: {message} (see --help)")


def _finite_positive(name):
    """argparse type of a physics multiplier flag: a float that passes the one physics check."""
    from ganmpc_jax.settings import check_multiplier

    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"--{name.replace('_', '-')} must be a number, got {text!r}")
        try:
            return check_multiplier("a", name, v)  # the task is not known yet: the range is the same for all
        except ValueError:
            raise argparse.ArgumentTypeError(f"--{name.replace('_', '-')} must be a finite number > 0 "
                                             f"(a multiplier of dm_control's default), got {text!r}") from None
    return parse


def _attribute_docs(cls) -> dict[str, str]:
    """``{field: description}`` from the "Attributes:" section of a dataclass's docstring (the
    docstring is the one owner of what each setting means; --help reads it)."""
    docs, names, lines = {}, None, (cls.__doc__ or "").split("Attributes:", 1)[-1].splitlines()
    for line in lines:
        stripped = line.strip()
        head, sep, rest = stripped.partition(": ")
        if sep and all(part.strip().isidentifier() for part in head.split("/")):
            names = [part.strip() for part in head.split("/")]
            for n in names:
                docs[n] = rest
        elif stripped and names:
            for n in names:
                docs[n] += " " + stripped
    return {k: v.replace("``", "").replace("%", "%%") for k, v in docs.items()}


def _parser() -> argparse.ArgumentParser:
    # The JAX-free settings only: --help and argument errors answer without importing JAX.
    from ganmpc_jax.settings import (ALGOS, CHOICES, FLOAT_ALLOWED, HPARAM_KEYS, PRESETS, STATIC_KEYS, TASKS, TrainConfig,
                                     _task_file, our_settings)
    from ganmpc_jax.settings import HParamsSpec as HParams

    p = _Parser(prog="ganmpc-jax", description="GAN-MPC in JAX (Burnwal et al., 2023).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    t = sub.add_parser("train", help="train an imitator (GAN-MPC or a baseline), then evaluate it")
    t.add_argument("--task", required=True, choices=TASKS)
    t.add_argument("--algo", default="gan-mpc", choices=ALGOS)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--out", type=pathlib.Path, help="run folder (default runs/<task>_<algo>_<physics>_s<seed>)")
    t.add_argument("--preset", default="paper", choices=sorted(PRESETS),
                   help="paper: the paper's Table A.4 with our measured choices where it is silent or its "
                        "literal reading fails (default; BENCHMARKS.md); paper-literal: the paper's settings alone, "
                        "Algorithm 1 read literally (1 GAN step each at lr 1e-5, Glorot terminal cost, effort "
                        "penalty; no per-task choice of ours); "
                        "smoke: every stage at tiny sizes")
    t.add_argument("--resume", action="store_true", help="continue the run in --out from its newest checkpoint")
    t.add_argument("--demos", type=pathlib.Path, help="demonstration .npz (default: the shipped set of --task)")
    t.add_argument("--no-eval", action="store_true", help="skip the final evaluation")
    g = t.add_argument_group("imitator physics (multipliers of dm_control's defaults)")
    from ganmpc_jax.settings import physics_doc

    for name, (allowed, tasks) in _physics_flags().items():
        flag = "--" + name.replace("_", "-")
        text = f"{physics_doc(tasks[0], name)} ({', '.join(tasks)})".replace("%", "%%")
        if allowed is not None:
            g.add_argument(flag, choices=[a for a in allowed if a is not None], help=text)
        else:
            g.add_argument(flag, type=_finite_positive(name), help=text)
    h = t.add_argument_group(
        "overrides of the configuration",
        "Defaults are the paper's settings of --task (configs/<task>.json; Table A.4), then our "
        "measured per-task choices (its 'ours'), then the preset, else the library default shown. "
        "Values in () are what is allowed.")
    fields = {f.name: f for f in dataclasses.fields(TrainConfig)}
    docs = {**_attribute_docs(TrainConfig), **_attribute_docs(HParams)}
    per_task = {task: our_settings(task) for task in TASKS}  # at the demonstrator's body
    by_body = {task: {k for e in _task_file(task).get("ours", {}).get("by_physics", []) for k in e["settings"]}
               for task in TASKS}

    def ours(key):  # a task's measured choice that replaces the library default
        got = [(f"{task} {v:g}" if isinstance(v, (int, float)) else f"{task} {v}")
               + (" at some bodies (per body: configs/<task>.json, ours.by_physics)"
                  if key in by_body[task] else "")
               for task, s in per_task.items() if (v := s.get(key)) is not None and not isinstance(v, (list, bool))]
        return f"; ours: {', '.join(got)}" if got else ""

    choices = {k: [a for a in v if a is not None] for k, v in CHOICES.items()}
    zero_ok = {"n_pre", "n_dyn", "n_mpc", "bc_epochs", "ns_epochs", "disc_steps", "gen_steps"}
    for key in STATIC_KEYS:
        if key in ("task", "algo"):
            continue
        default = fields[key].default
        flag = "--" + key.replace("_", "-")
        text = docs.get(key, "")
        if isinstance(default, tuple):
            h.add_argument(flag, type=lambda s: tuple(int(x) for x in s.split(",")), metavar="W1,W2,...",
                           help=f"{text} (positive integers, comma separated; default {','.join(map(str, default))})")
        elif key in choices:
            h.add_argument(flag, choices=choices[key], help=f"{text} (default {default}{ours(key)})")
        elif isinstance(default, float) or key == "ilqr_cost_tol":
            shown = "the solver's" if default is None else f"{default:g}"
            h.add_argument(flag, type=float, help=f"{text} ({FLOAT_ALLOWED[key]}; default {shown}{ours(key)})")
        else:
            h.add_argument(flag, type=int, help=f"{text} (integer >= {0 if key in zero_ok else 1}; default {default})")
    for key in HPARAM_KEYS:
        default = getattr(HParams(), key)
        allowed = "> 0" if key.startswith("lr") else "[0, 1)" if key == "polyak" else ">= 0"
        h.add_argument("--" + key.replace("_", "-"), type=float,
                       help=f"{docs.get(key, '')} (a finite number {allowed}; default {default:g}{ours(key)})")

    r = sub.add_parser("reproduce", help="the paper's table of a task, cell by cell (resumable): "
                       "results/<table>.json, .md and .png")
    r.add_argument("--table", required=True, type=_tables, metavar="TABLE[,TABLE...]|all",
                   help=f"one of {', '.join(TASKS)}, several comma separated, or all (the paper's three tables "
                        "in turn, each resumable)")
    r.add_argument("--algos",
                   help="comma separated, of bc, l2-mpc-sa, l2-mpc-s, gan-mpc, gan-mpc-partial (cheetah's "
                        "partially observed demonstrator); default: every column of the table (bc, l2-mpc-sa, "
                        "l2-mpc-s, gan-mpc, and gan-mpc-partial for cheetah); given, exactly those")
    r.add_argument("--seeds", type=int, default=3, help="training seeds per cell, trained in one vmapped call (default 3)")
    r.add_argument("--preset", default="paper", choices=sorted(PRESETS))
    r.add_argument("--variants", help="only these rows, by the paper's labels, e.g. P1,P3 or 'P3 C2.5 D1.5'")
    r.add_argument("--eval-episodes", type=int, help="evaluation episodes per seed (default: the preset's; paper 50)")
    r.add_argument("--eval-together", type=_eval_together, metavar="N|all",
                   help="seeds per evaluation call, each call's seeds saved as it ends (default: 1 on a CPU, where "
                        "it is as fast as all and a cut-short evaluation loses at most one seed; all on a GPU)")
    r.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="default results/")
    r.add_argument("--no-resume", action="store_true", help="rerun cells already in <out>/<table>.json (without it, a cell recorded with other "
                   "settings, e.g. before a default changed, is rerun and replaced; one with the same is skipped)")
    r.add_argument("--set", metavar="KEY=VALUE,...", help="change settings for every cell (static settings or "
                   "hyperparameters, e.g. action_ref=guess,action_weight=0.03), for an ablation table; the records "
                   "keep them as 'overrides' and the markdown lists them")
    r.add_argument("--merge", metavar="DIR[,DIR...]", help="run nothing: gather the cells recorded in "
                   "DIR/<table>.json (cells run side by side, one --out per core or machine) into --out's table, "
                   "each replacing the record of the same cell, and rewrite its .md and .png")
    r.add_argument("--quiet", action="store_true", help="a few lines per cell (start, saved, result) instead of "
                   "one per training iteration and evaluation tenth as well (the progress lines come from host callbacks, so without --quiet JAX "
                   "does not write the cells' programs to the persistent compilation cache)")

    w = sub.add_parser("sweep", help="a grid of physics x hyperparameters x seeds as one vmapped run; a run "
                       "folder per point and summary.md")
    w.add_argument("--task", required=True, choices=TASKS)
    w.add_argument("--algo", default="gan-mpc", choices=ALGOS)
    w.add_argument("--seeds", type=int, default=1, help="seeds per grid point (default 1)")
    w.add_argument("--first-seed", type=int, default=0, help="the first training seed (default 0; tune on "
                   "seeds >= 100, apart from the tables' 0, 1, 2; evaluation seeds are 1_000_000 + seed)")
    w.add_argument("--preset", default="paper", choices=sorted(PRESETS))
    w.add_argument("--out", type=pathlib.Path, required=True)
    for name, (_, tasks) in _physics_flags().items():
        w.add_argument("--" + name.replace("_", "-"), metavar="V1,V2,...",
                       help=f"comma-separated values ({', '.join(tasks)})")
    for key in HPARAM_KEYS:
        w.add_argument("--" + key.replace("_", "-"), metavar="V1,V2,...",
                       help=f"comma-separated values (default: the task's settings, else {getattr(HParams(), key):g})")
    w.add_argument("--quiet", action="store_true", help="no line per training iteration and evaluation tenth "
                   "(those come from host callbacks: without --quiet the program is not written to the persistent "
                   "compilation cache)")
    w.add_argument("--set", metavar="KEY=VALUE,...", help="fixed static settings for the whole sweep, e.g. "
                   "eval_episodes=10,n_mpc=5,dyn_hidden=64/64 (these change the compiled program, so they cannot vary)")
    w.add_argument("--resume", action="store_true", help="continue the sweep in --out that was cut short after "
                   "training (same command plus --resume): its points' checkpoints are restored and evaluated, not "
                   "trained again, and those evaluated keep their eval.json; refused if they were trained with "
                   "other settings")
    w.add_argument("--eval-together", type=_eval_together, metavar="N|all",
                   help="grid points per evaluation call, each call's points saved as it ends (default: 1 on a CPU, "
                        "where it is as fast as all and a cut-short evaluation loses at most one point; all on a GPU)")
    w.add_argument("--train-together", type=_eval_together, metavar="N|all", default="all",
                   help="grid points per training call, each call's points saved as it ends (default all: one "
                        "compiled call, the fastest; fewer keep the finished calls' points of a sweep cut short in "
                        "training, e.g. by a time limit, and --resume trains only the rest)")

    v = sub.add_parser("render", help="an MP4 of a run's policy beside a demonstration (needs ganmpc-jax[render])")
    v.add_argument("run_dir", type=pathlib.Path)
    v.add_argument("--out", type=pathlib.Path, help="default <run_dir>/video.mp4")
    v.add_argument("--steps", type=int, default=500, help="control steps (default 500, at most 1000)")
    v.add_argument("--seed", type=int, default=0, help="the episode's initial-state seed")

    xp = sub.add_parser("export", help="write demonstrations as a Minari dataset (needs ganmpc-jax[minari])")
    xp.add_argument("--task", required=True, choices=TASKS)
    xp.add_argument("--demos", type=pathlib.Path, help="demonstration .npz (default: the shipped set of --task)")
    xp.add_argument("--dataset-id", help="Minari id (default ganmpc/<task>-<algorithm>-v0)")
    xp.add_argument("--out", type=pathlib.Path, help="Minari datasets folder (default: Minari's, ~/.minari/datasets)")

    e = sub.add_parser("eval", help="re-evaluate a run folder's newest checkpoint (writes "
                       "eval-<checkpoint>-<seed>-<episodes>.json; the training-time eval.json stays)")
    e.add_argument("run_dir", type=pathlib.Path)
    e.add_argument("--episodes", type=int, help="default: the run's eval_episodes (paper: 50)")
    e.add_argument("--seed", type=int, help="evaluation key (default: the run's own, eval_seed(training seed) = "
                   "1000000 + seed, the one its training-time evaluation and its table cell used)")

    x = sub.add_parser("expert", help="train a demonstrator (brax SAC) with default physics")
    x.add_argument("--task", required=True, choices=TASKS)
    x.add_argument("--out", type=pathlib.Path, required=True)
    x.add_argument("--seed", type=int, default=0)
    x.add_argument("--num-timesteps", type=int, help="override the task's default budget (env steps)")
    x.add_argument("--num-evals", type=int, default=20,
                   help="evaluations (each saves a checkpoint; the best is kept; default 20)")
    x.add_argument("--time-limit", type=float, metavar="SECONDS",
                   help="stop at the first evaluation after this many seconds and keep the best policy so far")

    d = sub.add_parser("demos", help="record demonstrations with a trained demonstrator")
    d.add_argument("--task", required=True, choices=TASKS)
    d.add_argument("--expert", type=pathlib.Path, required=True, help="folder written by `ganmpc-jax expert`")
    d.add_argument("--episodes", type=int, default=50)
    d.add_argument("--seed", type=int, default=12345)
    d.add_argument("--out", type=pathlib.Path, help="default: the package's shipped file for --task")
    for sp in sub.choices.values():  # every command compiles JAX programs
        c = sp.add_argument_group("compilation cache")
        c.add_argument("--compile-cache", type=pathlib.Path, metavar="DIR",
                       help="JAX's persistent compilation cache, so that a second run of the same configuration "
                            f"skips compiling (default $GANMPC_JAX_CACHE or {_default_cache_dir()})")
        c.add_argument("--no-compile-cache", action="store_true", help="compile everything afresh in this process")

    m = sub.add_parser("compare", help="sweep folders against a base sweep, seed for seed (the rule for adopting "
                       "an option: higher at every seed and by more than the differences' std)")
    m.add_argument("base", type=pathlib.Path, help="the reference sweep folder (one hyperparameter point per physics)")
    m.add_argument("arms", type=pathlib.Path, nargs="+", help="sweep folders to compare with it")
    m.add_argument("--json", type=pathlib.Path, metavar="FILE", help="also write the comparisons as JSON")
    return p


def _default_cache_dir() -> pathlib.Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(base) / "ganmpc-jax" / "jax"


def _enable_compile_cache(args) -> pathlib.Path | None:
    """Points JAX's persistent compilation cache at the chosen folder (before anything compiles).

    Every program is cached however quick its compile (JAX's default skips those under a second),
    since a run's many small programs add up. Returns the folder, or None when turned off."""
    if getattr(args, "no_compile_cache", False) or not hasattr(args, "compile_cache"):  # compare compiles nothing
        return None
    folder = args.compile_cache or pathlib.Path(os.environ.get("GANMPC_JAX_CACHE") or _default_cache_dir())
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CliError(f"--compile-cache {folder}: cannot create it ({e.strerror}); pass another folder or "
                       "--no-compile-cache") from None
    use_compile_cache(folder)
    return folder


def use_compile_cache(folder: pathlib.Path) -> None:
    """JAX's persistent compilation cache in ``folder``, every program cached (the CLI's and the
    benchmarks' one setting of it)."""
    import jax

    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


class _Progress:
    """A one-line progress bar with ETA on stderr."""

    def __init__(self, total: int, label: str):
        self.total, self.label, self.t0, self.done = max(total, 1), label, time.time(), 0

    def update(self, done: int, note: str = ""):
        self.done = done
        el = time.time() - self.t0
        eta = el / done * (self.total - done) if done else float("nan")
        width = 24
        fill = int(width * done / self.total)
        bar = "#" * fill + "-" * (width - fill)
        eta_s = "?" if math.isnan(eta) else f"{eta:5.0f}s"
        end = "\n" if done >= self.total or not sys.stderr.isatty() else "\r"
        sys.stderr.write(f"{self.label} [{bar}] {done}/{self.total} {el:6.1f}s elapsed, ETA {eta_s} {note}{end}")
        sys.stderr.flush()


def _versions() -> dict:
    from ganmpc_jax.versions import versions

    return versions()


def _physics_from_args(args) -> dict:
    physics = {}
    flags = _physics_flags()
    for name, (_, tasks) in flags.items():
        v = getattr(args, name)
        if v is None:
            continue
        if args.task not in tasks:
            allowed = [n for n, (_, ts) in flags.items() if args.task in ts]
            raise CliError(f"--{name.replace('_', '-')} does not apply to task {args.task}; "
                           f"its physics flags are {['--' + a.replace('_', '-') for a in allowed]}")
        physics[name] = v
    return physics


def _writable_dir(path: pathlib.Path) -> None:
    """Creates ``path`` if needed and checks a file can be written there; else one CliError."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise CliError(f"--out {path} is not a writable folder: {e.strerror or e}") from None


def _default_out(task, algo, physics, seed, preset="paper") -> pathlib.Path:
    """``runs/<task>_<algo>_<physics>_s<seed>``, with ``_<preset>`` unless the preset is the paper's
    (so a smoke run and a paper run of one imitator never share a folder)."""
    tag = "_".join(f"{k}{v:g}" if isinstance(v, float) else f"{k}-{v}" for k, v in sorted(physics.items())) or "default"
    suffix = "" if preset == "paper" else f"_{preset}"
    return pathlib.Path("runs") / f"{task}_{algo}_{tag}_s{seed}{suffix}"


def _write_json(path: pathlib.Path, obj) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, path)


def _evaluate(models, policy, physics_params, seed, episodes, length, demo_return) -> dict:
    """The evaluation in about ten pieces, with a progress bar whose ETA leaves compilation out."""
    import jax
    import numpy as np

    from ganmpc_jax import evaluate
    from ganmpc_jax.train import compiled, eval_piece

    fns = compiled(models)
    episodes, length = int(episodes), int(length)
    chunk = eval_piece(length)
    t0 = time.time()
    states = fns.eval_start(jax.random.PRNGKey(seed), physics_params, episodes)
    advance = fns.eval_advance.lower(policy, states, physics_params, chunk).compile()  # compile apart
    compile_s = time.time() - t0
    print(f"evaluation: {episodes} episodes x {length} steps; compiled in {compile_s:.1f}s", file=sys.stderr)
    bar = _Progress(length, "evaluating")
    rewards = []
    for done in range(chunk, length + 1, chunk):
        states, (_, _, r) = advance(policy, states, physics_params)
        rewards.append(np.asarray(r))
        bar.update(done, "steps")
    returns = np.concatenate(rewards, axis=1).sum(axis=1)
    result = evaluate.record(returns, float(demo_return), seed=seed, length=length, wall_s=time.time() - t0)
    result["compile_s"] = compile_s
    result["run_s"] = result["wall_s"] - compile_s
    if models.config.algo != "bc":  # what a receding-horizon decision cost, in solver iterations
        result["ilqr_iterations_per_step"] = float(np.sum(states.mpc.iterations) / max(1, np.sum(states.mpc.steps)))
        print(f"evaluation: {result['run_s']:.1f}s after compiling, {result['ilqr_iterations_per_step']:.2f} iLQR "
              f"iterations per decision (mpc_guess={models.config.mpc_guess})", file=sys.stderr)
    return result


def _rel(result) -> str:
    if result["relative_reward"] is None:
        return "undefined (the demonstrator's return is 0)"
    return f"{result['relative_reward']:.3f} +- {result['relative_std']:.3f}"


def cmd_train(args) -> int:
    import jax

    from ganmpc_jax import checkpoint, config as cfg_lib, demos as demos_lib, envs
    from ganmpc_jax.agent import make_models
    from ganmpc_jax.runs import abstract_state, physics_differ, read_config
    from ganmpc_jax.train import compiled, demo_data, policy_of

    physics = _physics_from_args(args)
    overrides = {k: getattr(args, k) for k in cfg_lib.STATIC_KEYS + cfg_lib.HPARAM_KEYS
                 if k not in ("task", "algo") and getattr(args, k, None) is not None}
    try:
        physics_params = envs.physics_params(args.task, **physics)  # validates the physics
        config, hparams = cfg_lib.resolve(args.task, args.algo, args.preset, overrides, physics=physics)
    except ValueError as e:
        raise CliError(str(e)) from None
    out = args.out or _default_out(args.task, args.algo, physics, args.seed, args.preset)
    demo_path = str(args.demos) if args.demos else None
    resolved = dict(config=config.to_dict(), hparams=hparams.to_dict(), physics=physics,
                    physics_revision=cfg_lib.physics_revision(args.task, physics), seed=args.seed,
                    preset=args.preset, demos=demo_path, versions=_versions(),
                    device=str(jax.devices()[0].device_kind))
    if (out / "config.json").exists() and not args.resume:
        raise CliError(f"{out} already holds a run; pass --resume to continue it or choose another --out")
    if args.resume:
        old = read_config(out)
        if isinstance(old.get("hparams"), dict):  # a field added since is read at its default
            old["hparams"] = cfg_lib.recorded_hparams(old["hparams"])
        keys = ("config", "hparams", "seed", "demos")
        diff = [k for k in keys if old.get(k) != json.loads(json.dumps(resolved[k]))]
        # the physics as they simulate today (a keyword's value may be renamed since)
        if "config" not in diff and (now := physics_differ(old, physics, out / "config.json")) is not None:
            renamed = f" (recorded as {old.get('physics')}, named {now} today)" if old.get("physics") != now else ""
            diff.append(f"physics: that run's {now or 'default'}{renamed} against {physics or 'default'}")
        if diff:
            raise CliError(f"--resume: the settings differ from {out}/config.json in {diff}")

    _writable_dir(out)  # before any heavy work: one line, not a traceback after minutes
    demos = demos_lib.load(args.task, demo_path)
    data = demo_data(demos, config)
    models = make_models(config)
    if not args.resume:
        _write_json(out / "config.json", resolved)
    print(f"ganmpc-jax train: task={config.task} algo={config.algo} physics={physics or 'default'} "
          f"seed={args.seed} -> {out}", file=sys.stderr)
    print(f"demonstrations: {config.num_demos} x {config.traj_len} steps from "
          f"{demo_path or demos_lib.default_path(args.task)} ({demos.metadata.get('algorithm', '?')}, "
          f"their mean return over the {config.eval_len}-step evaluation length {float(data.demo_return):.1f}, "
          f"the relative reward's denominator)", file=sys.stderr)

    fns = compiled(models)
    ckpt_dir = out / "checkpoints"
    t0 = time.time()
    if args.resume and checkpoint.latest_step(ckpt_dir) is not None:
        start, state = checkpoint.restore(ckpt_dir, abstract_state(models, hparams, data))
        print(f"resumed from checkpoint {start}", file=sys.stderr)
    else:
        state = fns.init(jax.random.PRNGKey(args.seed), hparams, data)
        jax.block_until_ready(state)
        start = 0
        checkpoint.save(ckpt_dir, 0, state)
        print(f"initialisation (pre-training, compile included): {time.time() - t0:.1f}s", file=sys.stderr)

    from tensorboardX import SummaryWriter

    writer = SummaryWriter(str(out))
    t_c = time.time()
    step_fn = fns.step.lower(state, hparams, physics_params, data).compile()  # compile apart from the ETA
    print(f"training iteration compiled in {time.time() - t_c:.1f}s", file=sys.stderr)
    bar = _Progress(config.n_mpc - start, "training")
    with open(out / "metrics.jsonl", "a") as log:
        for it in range(start, config.n_mpc):
            t_it = time.time()
            state, metrics = step_fn(state, hparams, physics_params, data)
            metrics = {k: float(v) for k, v in jax.device_get(metrics).items()}
            metrics.update(iteration=it + 1, wall_s=time.time() - t_it)
            if not all(math.isfinite(v) for v in metrics.values()):
                raise CliError(f"iteration {it + 1} produced non-finite metrics {metrics}; "
                               f"checkpoint {it} in {ckpt_dir} is intact")
            log.write(json.dumps(metrics) + "\n")
            log.flush()
            for k, v in metrics.items():
                writer.add_scalar(k, v, it + 1)
            checkpoint.save(ckpt_dir, it + 1, state)
            note = " ".join(f"{k}={metrics[k]:.3g}" for k in ("rollout_return", "disc_loss", "gen_loss") if k in metrics)
            bar.update(it + 1 - start, note)
    writer.close()
    train_wall = time.time() - t0
    if args.no_eval:
        print(f"training done in {train_wall:.1f}s (evaluation skipped)", file=sys.stderr)
        return 0
    print(f"training done in {train_wall:.1f}s; evaluating {config.eval_episodes} episodes of "
          f"{config.eval_len} steps", file=sys.stderr)
    from ganmpc_jax.evaluate import eval_seed

    result = _evaluate(models, policy_of(state, hparams), physics_params, eval_seed(args.seed),
                       config.eval_episodes, config.eval_len, data.demo_return)
    result.update(train_wall_s=train_wall, checkpoint=config.n_mpc,
                  date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"))
    _write_json(out / "eval.json", result)
    print(f"return {result['mean']:.1f} +- {result['std']:.1f} over {result['episodes']} episodes; "
          f"relative reward {_rel(result)} (demonstrator {result['demonstrator_return']:.1f}); "
          f"total {time.time() - t0:.1f}s")
    return 0


def _parse_set(text: str | None, hparams: bool = False) -> dict:
    """``--set KEY=VALUE,...``: static settings (tuples as ``64/64``), and with ``hparams`` also
    :class:`HParams` fields (numbers); one CliError naming a bad key or value."""
    from ganmpc_jax.settings import HPARAM_KEYS, STATIC_KEYS, TrainConfig

    allowed = sorted(set(STATIC_KEYS) - {"task", "algo"}) + (sorted(HPARAM_KEYS) if hparams else [])
    out: dict = {}
    for item in filter(None, (text or "").split(",")):
        key, _, value = item.partition("=")
        if key not in allowed:
            what = "setting" if hparams else "static setting"
            raise CliError(f"--set: {key!r} is not a {what}; allowed: {allowed}")
        try:
            if key in HPARAM_KEYS:
                out[key] = float(value)
                if not math.isfinite(out[key]):
                    raise ValueError
                continue
            default = getattr(TrainConfig(), key)
            out[key] = (tuple(int(x) for x in value.split("/")) if isinstance(default, tuple) else
                        type(default)(value) if default is not None else value)
        except ValueError:
            raise CliError(f"--set: bad value {value!r} for {key}") from None
    return out


def _tables(text: str) -> list[str]:
    """``--table``: one task, several comma separated (in the order given, repeats dropped), or ``all``
    (the paper's three tables in its order: cartpole, pendulum, cheetah)."""
    from ganmpc_jax.settings import TASKS

    names = list(TASKS) if text.strip() == "all" else [t.strip() for t in text.split(",") if t.strip()]
    bad = [t for t in names if t not in TASKS]
    if bad or not names:  # the parser reports it (one line, exit 2) before anything imports jax
        raise argparse.ArgumentTypeError(f"unknown {bad or [text]}; allowed {list(TASKS)}, comma separated, or all")
    return list(dict.fromkeys(names))


def _eval_together(text: str) -> int | str:
    """``--eval-together`` and ``--train-together``: a whole number >= 1 or ``all``."""
    if text.strip() == "all":
        return "all"
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: a whole number >= 1 or all")
    return n


def _together(value: int | str | None, seeds: int) -> int | None:
    """``--eval-together``'s value as :func:`ganmpc_jax.reproduce.run_cell` and
    :func:`ganmpc_jax.sweep.run_sweep` take it (``seeds``: how many a call could hold at most)."""
    return seeds if value == "all" else value


def cmd_reproduce(args) -> int:
    from ganmpc_jax import reproduce

    tables = args.table  # a list: _tables parsed it
    # Without --algos, every column; reproduce.cells keeps gan-mpc-partial to the cheetah's table.
    algos = [a.strip() for a in args.algos.split(",") if a.strip()] if args.algos is not None else list(reproduce.ALGOS)
    bad = [a for a in algos if a not in reproduce.ALGOS]
    if bad:
        raise CliError(f"--algos: unknown {bad}; allowed {list(reproduce.ALGOS)}")
    if algos == []:
        raise CliError(f"--algos: empty; allowed {list(reproduce.ALGOS)}, comma separated")
    if args.seeds < 1:
        raise CliError(f"--seeds must be >= 1, got {args.seeds}")
    if args.eval_episodes is not None and args.eval_episodes < 1:
        raise CliError(f"--eval-episodes must be >= 1, got {args.eval_episodes}")
    variants = [v.strip() for v in args.variants.split(",")] if args.variants else None
    if variants and len(tables) > 1:
        raise CliError(f"--variants names rows of one table; got --table {','.join(tables)}")
    for table in tables:
        known = [reproduce.label(table, row["physics"]) for row in reproduce.table_rows(table)]
        if variants and any(v not in known for v in variants):
            raise CliError(f"--variants: unknown {[v for v in variants if v not in known]}; the {table} table has {known}")
    _writable_dir(args.out)
    if args.merge:
        return _merge_tables(tables, args)
    overrides = _parse_set(args.set, hparams=True)
    if args.eval_episodes:
        overrides["eval_episodes"] = args.eval_episodes
    if overrides and args.out == pathlib.Path("results") and any(k != "eval_episodes" for k in overrides):
        print("note: --set changes a cell's settings; its records are kept apart from the defaults' only by "
              "their 'overrides' (consider another --out for an ablation)", file=sys.stderr)
    t0 = time.time()
    log = lambda s: print(f"[{time.time() - t0:7.1f}s] {s}", file=sys.stderr, flush=True)  # noqa: E731
    for table in tables:
        if not reproduce.cells(table, algos, variants):  # e.g. only gan-mpc-partial, which is cheetah's
            log(f"{table}: no cell of --algos {args.algos} in this table; skipped")
            continue
        records = reproduce.reproduce(table, algos=algos, seeds=args.seeds, out=args.out, preset=args.preset,
                                      overrides=overrides, variants=variants, resume=not args.no_resume, log=log,
                                      quiet=args.quiet, eval_together=_together(args.eval_together, args.seeds))
        _render_table(table, records, args.out)
        print(f"wrote {args.out / (table + '.json')}, .md and .png in {time.time() - t0:.0f}s", file=sys.stderr)
    return 0


def _render_table(table: str, records: list[dict], out: pathlib.Path) -> None:
    """``<out>/<table>.md`` and ``.png`` from the records; the markdown printed."""
    from ganmpc_jax import reproduce

    text = reproduce.write_markdown(table, records, out / f"{table}.md")
    try:
        reproduce.write_chart(table, records, out / f"{table}.png")
    except ImportError as e:  # matplotlib is a dependency, but a --no-deps install may lack it
        print(f"chart skipped ({e}); the .json and .md are written", file=sys.stderr)
    print(text)


def _merge_tables(tables: list[str], args) -> int:
    """``reproduce --merge``: each table's records from the given folders into ``--out``'s; a table
    that none of the folders holds is skipped, a folder that holds none of them is an error."""
    from ganmpc_jax import reproduce

    given = [f for f, on in (("--set", args.set), ("--eval-episodes", args.eval_episodes),
                             ("--variants", args.variants), ("--no-resume", args.no_resume)) if on]
    if given:
        raise CliError(f"--merge runs nothing, so {', '.join(given)} would be ignored; leave it out")
    dirs = [pathlib.Path(d.strip()) for d in args.merge.split(",") if d.strip()]
    missing = [str(d) for d in dirs if not d.is_dir()]
    if not dirs or missing:
        raise CliError(f"--merge: {'no such folder ' + str(missing) if missing else 'no folder given'}; "
                       "give the --out folders of the runs to gather, comma separated")
    empty = [str(d) for d in dirs if not any((d / f"{t}.json").is_file() for t in tables)]
    if empty:
        raise CliError(f"--merge: {empty} hold no {' or '.join(t + '.json' for t in tables)}")
    for table in tables:
        sources = [d for d in dirs if (d / f"{table}.json").is_file()]
        if not sources:
            continue
        records = reproduce.merge(table, args.out, sources, log=lambda s: print(s, file=sys.stderr))
        _render_table(table, records, args.out)
        print(f"merged {len(sources)} folder(s) into {args.out / (table + '.json')}, .md and .png", file=sys.stderr)
    return 0


def cmd_sweep(args) -> int:
    from ganmpc_jax import sweep
    from ganmpc_jax.settings import HPARAM_KEYS

    def values(flag, text, parse):
        try:
            vals = [parse(v) for v in text.split(",") if v.strip()]
        except (ValueError, argparse.ArgumentTypeError) as e:
            raise CliError(f"--{flag.replace('_', '-')}: expected comma-separated values, got {text!r} ({e})") from None
        if not vals:
            raise CliError(f"--{flag.replace('_', '-')}: no values given")
        return vals

    physics = {name: values(name, text, _finite_positive(name) if _physics_flags()[name][0] is None else str)
               for name, text in _physics_from_args(args).items()}  # the flags' task check, as train's
    hparams = {k: values(k, getattr(args, k), float) for k in HPARAM_KEYS if getattr(args, k) is not None}
    if args.seeds < 1:
        raise CliError(f"--seeds must be >= 1, got {args.seeds}")
    overrides = _parse_set(args.set)
    points = sweep.grid(physics, hparams, args.seeds, args.first_seed)
    from ganmpc_jax import envs

    try:
        for p in points:
            envs.physics_params(args.task, **p["physics"])
        sweep.point_hparams(args.task, args.algo, points, preset=args.preset, overrides=overrides)
    except ValueError as e:
        raise CliError(str(e)) from None
    if (args.out / "summary.json").exists():
        raise CliError(f"{args.out} already holds a finished sweep ({args.out / 'summary.md'}); choose another --out")
    if not args.resume and any((args.out / sweep._name(p) / "config.json").exists() for p in points):
        raise CliError(f"{args.out} already holds the points of a sweep cut short; continue it with the same command "
                       "and --resume, or choose another --out")
    _writable_dir(args.out)
    t0 = time.time()
    log = lambda s: print(f"[{time.time() - t0:7.1f}s] {s}", file=sys.stderr, flush=True)  # noqa: E731
    sweep.run_sweep(args.task, args.algo, points, args.out, preset=args.preset, overrides=overrides, log=log,
                    quiet=args.quiet, resume=args.resume, eval_together=_together(args.eval_together, len(points)),
                    train_together=_together(args.train_together, len(points)))
    print((args.out / "summary.md").read_text())
    return 0


def cmd_render(args) -> int:
    from ganmpc_jax import render

    if args.steps < 1:
        raise CliError(f"--steps must be >= 1, got {args.steps}")
    out = args.out or args.run_dir / "video.mp4"
    if not (args.run_dir / "config.json").is_file():
        raise CliError(f"not a run folder: {args.run_dir / 'config.json'} is missing")
    _writable_dir(out.parent)
    try:
        info = render.render_run(args.run_dir, out, steps=args.steps, seed=args.seed)
    except ImportError as e:
        raise CliError(str(e)) from None
    print(f"wrote {info['path']}: {info['frames']} frames; return over them: imitator "
          f"{info['imitator_return']:.1f}, demonstrator {info['demonstrator_return']:.1f}")
    return 0


def cmd_export(args) -> int:
    from ganmpc_jax import demos as demos_lib, export

    d = demos_lib.load(args.task, str(args.demos) if args.demos else None)
    dataset_id = args.dataset_id or f"ganmpc/{args.task}-{d.metadata.get('algorithm', 'unknown')}-v0"
    if args.out is not None:
        _writable_dir(args.out)
    try:
        ds = export.to_minari(d, dataset_id, root=args.out)
    except (ImportError, ValueError) as e:
        raise CliError(str(e)) from None
    print(f"wrote Minari dataset {dataset_id}: {ds.total_episodes} episodes, {ds.total_steps} steps")
    return 0


def cmd_eval(args) -> int:
    from ganmpc_jax.runs import load_state, save_eval
    from ganmpc_jax.train import policy_of

    if args.episodes is not None and args.episodes < 1:
        raise CliError(f"--episodes must be >= 1, got {args.episodes}")
    from ganmpc_jax.evaluate import eval_seed

    resolved, models, hparams, physics_params, data, step, state = load_state(args.run_dir)
    episodes = args.episodes if args.episodes is not None else models.config.eval_episodes
    seed = args.seed if args.seed is not None else eval_seed(int(resolved.get("seed", 0)))
    result = _evaluate(models, policy_of(state, hparams), physics_params, seed, episodes,
                       models.config.eval_len, data.demo_return)
    # One file per (checkpoint, seed, episodes): the training-time eval.json is never replaced.
    out, _ = save_eval(args.run_dir, result, step)
    print(f"wrote {out}", file=sys.stderr)
    print(f"checkpoint {step}: return {result['mean']:.1f} +- {result['std']:.1f} over {episodes} episodes; "
          f"relative reward {_rel(result)}")
    return 0


def cmd_expert(args) -> int:
    from ganmpc_jax import experts

    if (args.out / "expert.json").exists():
        raise CliError(f"{args.out} already holds an expert; choose another --out")
    if args.num_timesteps is not None and args.num_timesteps < 1:
        raise CliError(f"--num-timesteps must be >= 1, got {args.num_timesteps}")
    if args.num_evals < 2:
        raise CliError(f"--num-evals must be >= 2, got {args.num_evals}")
    if args.time_limit is not None and not (math.isfinite(args.time_limit) and args.time_limit > 0):
        raise CliError(f"--time-limit must be a number of seconds > 0, got {args.time_limit}")
    _writable_dir(args.out)
    overrides = {"num_timesteps": args.num_timesteps} if args.num_timesteps else {}
    total = args.num_timesteps or experts.EXPERT_SETTINGS[args.task]["num_timesteps"]
    t0 = time.time()

    def progress(step, metrics):
        el = time.time() - t0
        ret = metrics.get("eval/episode_reward", float("nan"))
        eta = f"{el / step * (total - step):6.0f}s" if step else "     ?"
        print(f"[{el:7.1f}s] env steps {step:>9,d}/{total:,d}  ETA {eta}  eval return (deterministic) {ret:7.1f}"
              f"  best {metrics.get('best_return', float('nan')):7.1f} at {metrics.get('best_step', 0):,d}",
              file=sys.stderr, flush=True)

    expert, info = experts.train(args.task, seed=args.seed, progress_fn=progress, num_evals=args.num_evals,
                                 time_limit=args.time_limit, checkpoint_dir=args.out / "checkpoints", **overrides)
    experts.save(args.out, expert)
    note = " (stopped at --time-limit)" if info["stopped_early"] else ""
    print(f"expert saved to {args.out}{note}: best evaluation {info['best_return']:.1f} at {info['env_steps']:,d} "
          f"env steps, {info['wall_s']:.0f}s; brax's per-evaluation checkpoints in {info['checkpoint_dir']}")
    return 0


def cmd_demos(args) -> int:
    import jax

    from ganmpc_jax import demos as demos_lib, envs, experts, recording

    if args.episodes < 1:
        raise CliError(f"--episodes must be >= 1, got {args.episodes}")
    expert = experts.load(args.expert)
    if expert.task != args.task:
        raise CliError(f"{args.expert} is an expert for {expert.task}, not {args.task}")
    env = envs.make(args.task)
    t0 = time.time()
    arrays = recording.record(env, expert.policy(), num_episodes=args.episodes, seed=args.seed,
                            action_repeat=expert.config["action_repeat"])
    meta = dict(task=args.task, physics={}, algorithm=expert.config["algo"], seed=args.seed,
                expert_seed=expert.config["seed"], training_steps=expert.config["training_steps"],
                action_repeat=expert.config["action_repeat"], versions=_versions(),
                train_wall_s=expert.config.get("train_wall_s"), train_device=expert.config.get("device"),
                device=str(jax.devices()[0].device_kind),
                note="every control step recorded; the policy acts every action_repeat steps and holds its action")
    path = demos_lib.save(args.out or demos_lib.default_path(args.task), arrays, meta)
    rets = arrays["rewards"].sum(axis=1)
    print(f"{args.episodes} demonstrations -> {path}: return {rets.mean():.1f} +- {rets.std():.1f} "
          f"(min {rets.min():.1f}) in {time.time() - t0:.0f}s")
    return 0


def cmd_compare(args) -> int:
    from ganmpc_jax import compare

    found = compare.compare_sweeps(args.base, args.arms)
    if args.json:
        try:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(found, indent=1))
        except OSError as e:
            raise CliError(f"--json {args.json}: cannot write it ({e.strerror or e})") from None
    print(compare.compare_markdown(args.base, found))
    return 0


def main(argv: list[str] | None = None) -> int:
    from ganmpc_jax.errors import CheckpointError, DemoError, RunError, TableError

    try:
        args = _parser().parse_args(argv)
        _enable_compile_cache(args)
        return {"train": cmd_train, "eval": cmd_eval, "expert": cmd_expert, "demos": cmd_demos,
                "reproduce": cmd_reproduce, "export": cmd_export,
                "sweep": cmd_sweep, "render": cmd_render, "compare": cmd_compare}[args.command](args)
    except CliError as e:
        print(f"ganmpc-jax: error: {e}", file=sys.stderr)
        return 2
    except (DemoError, CheckpointError, RunError, TableError, FileNotFoundError) as e:
        print(f"ganmpc-jax: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ganmpc-jax: interrupted; the newest checkpoint is intact (continue with --resume)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
