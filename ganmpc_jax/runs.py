"""Run folders: what a training run writes, and loading a trained policy back.

A run folder holds::

    config.json      the resolved settings: static config, hyperparameters, physics (and the
                     revision of its definition, ``physics_revision``), seed, demos
    metrics.jsonl    one JSON object per iteration (``train``); ``metrics.json``, each metric's list
                     over iterations (sweeps and table cells)
    events.*         TensorBoard event files (the same metrics)
    checkpoints/N/   orbax checkpoints of the whole TrainState after iteration N
    eval.json        {mean, std, episodes, returns, demonstrator_return, relative_reward, ...}
    eval-C-S-E.json  a later evaluation of checkpoint C with key S over E episodes (:func:`save_eval`)
    trained.json     written last by :func:`save_trained` (sweeps and table cells): the run is complete

:func:`load_policy` turns a run folder into pure, jit-able functions that drive any loop,
dm_control's own CPU environment included.
"""

from __future__ import annotations

from ganmpc_jax.errors import RunError  # noqa: F401  (re-exported: runs.RunError)

import datetime
import json
import pathlib
import shutil
from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax import checkpoint, config as config_lib, demos as demos_lib, envs
from ganmpc_jax.agent import make_models, make_receding_actor
from ganmpc_jax.config import HParams, TrainConfig
from ganmpc_jax.train import DemoData, TrainState, demo_data, init_state, policy_of
from ganmpc_jax.versions import versions

IN_MEMORY = "in memory"  # config.json's "demos" for demonstrations passed as a loaded Demos, not a path


def read_config(run_dir: str | pathlib.Path) -> dict:
    path = pathlib.Path(run_dir) / "config.json"
    if not path.is_file():
        raise RunError(f"not a run folder: {path} is missing")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise RunError(f"corrupt {path}: {e}") from None


def physics_of(resolved: dict, where: Any = "config.json") -> dict:
    """A run's physics keywords as they simulate today (:func:`ganmpc_jax.config.physics_today`),
    from a resolved ``config.json`` dict and its ``physics_revision``. A folder that records no
    revision (written before run folders carried one) is taken as revision 1 unless its physics
    sets a keyword whose definition has changed since: then which one it was trained with cannot
    be told, and one :class:`RunError` says what to add to ``where``."""
    task, physics = resolved["config"]["task"], dict(resolved["physics"])
    revision = resolved.get("physics_revision")
    try:
        if revision is None:
            now = config_lib.physics_revision(task, physics)
            if now != 1:
                raise RunError(f"{where} records no physics_revision, and its physics {physics} set a keyword whose "
                               f"definition changed (now revision {now}); add \"physics_revision\": 1 to it if the "
                               f"run was trained before that change, {now} if after")
            revision = 1
        return config_lib.physics_today(task, physics, revision)
    except RunError:
        raise
    except ValueError as e:
        raise RunError(f"{where}: {e}") from None


def physics_differ(resolved: dict, physics: dict, where: Any = "config.json") -> dict | None:
    """``None`` where the run of a resolved ``config.json`` dict was trained with ``physics`` as
    they simulate today (:func:`physics_of`, defaults filled in on both sides); else the run's own
    physics under today's names, its keywords away from their defaults only (what ``--resume`` of
    ``train`` and ``sweep`` refuses to continue with other physics)."""
    task = resolved["config"]["task"]
    trained = config_lib.check_physics(task, physics_of(resolved, where))
    if trained == config_lib.check_physics(task, physics):
        return None
    defaults = config_lib.check_physics(task, {})
    return {k: v for k, v in trained.items() if v != defaults[k]}


def settings_of(resolved: dict, where: Any = "config.json") -> tuple[TrainConfig, HParams, dict]:
    """``(config, hparams, physics)`` from a resolved ``config.json`` dict, the physics as they
    simulate today (:func:`physics_of`)."""
    static = {k: (tuple(v) if isinstance(v, list) else v) for k, v in resolved["config"].items()}
    return TrainConfig(**static), HParams(**resolved["hparams"]), physics_of(resolved, where)


def abstract_state(models, hparams: HParams, data: DemoData) -> TrainState:
    """The state's structure (``ShapeDtypeStruct`` leaves) without running pre-training."""
    return jax.eval_shape(lambda k: init_state(k, models, hparams, data), jax.random.PRNGKey(0))


def load_state(run_dir: str | pathlib.Path, step: int | None = None):
    """Restores a run's newest (or ``step``) checkpoint.

    Returns:
      ``(resolved_config_dict, models, hparams, physics_params, data, step, state)``.
    """
    run_dir = pathlib.Path(run_dir)
    resolved = read_config(run_dir)
    config, hparams, physics = settings_of(resolved, run_dir / "config.json")
    if resolved.get("demos") == IN_MEMORY:
        raise RunError(f"{run_dir}: its demonstrations were passed to the sweep in memory, not as a file, so "
                       "they cannot be loaded again; pass a path (run_sweep(..., demos=PATH)) to keep the run loadable")
    models = make_models(config)
    data = demo_data(demos_lib.load(config.task, resolved.get("demos")), config)
    like = abstract_state(models, hparams, data)
    step, state = checkpoint.restore(run_dir / "checkpoints", like, step)
    return resolved, models, hparams, envs.physics_params(config.task, **physics), data, step, state


def save_trained(folder: str | pathlib.Path, *, config: TrainConfig, hparams: HParams, physics: dict, seed: int,
                 preset: str, demos: str | None, state: TrainState, metrics: dict, train_wall_s: float) -> None:
    """Writes one trained run as a run folder: ``config.json`` (what :func:`load_state` reads),
    ``metrics.json`` (each metric's list over iterations), the state as ``checkpoints/<n_mpc>/``,
    and last ``trained.json`` (wall time, device, date), whose presence says the folder is complete.

    ``demos`` is the demonstrations' ``.npz`` path, ``None`` for the task's shipped set, or
    :data:`IN_MEMORY`. A checkpoint ``n_mpc`` already in a folder without ``trained.json`` is a save
    cut short (or a run whose training was cut short), not a run: it is replaced.
    """
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    stale = folder / "checkpoints" / str(int(config.n_mpc))
    if stale.is_dir() and not (folder / "trained.json").is_file():
        shutil.rmtree(stale)
    device = str(jax.devices()[0].device_kind)
    (folder / "config.json").write_text(json.dumps(dict(
        config=config.to_dict(), hparams=hparams.to_dict(), physics=dict(physics),
        physics_revision=config_lib.physics_revision(config.task, physics), seed=int(seed), preset=preset,
        demos=demos, versions=versions(), device=device), indent=1, sort_keys=True))
    (folder / "metrics.json").write_text(json.dumps({k: np.asarray(v).tolist() for k, v in metrics.items()}))
    checkpoint.save(folder / "checkpoints", config.n_mpc, state)
    (folder / "trained.json").write_text(json.dumps(dict(
        train_wall_s=float(train_wall_s), device=device,
        date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")), indent=1))


def eval_path(run_dir: str | pathlib.Path, checkpoint: int, seed: int, episodes: int) -> pathlib.Path:
    """Where a run folder keeps an evaluation of its checkpoint ``checkpoint`` with evaluation key
    ``seed`` over ``episodes`` episodes, ``eval-<checkpoint>-<seed>-<episodes>.json`` (``ganmpc-jax
    eval`` and table cells share it; the training-time ``eval.json`` is another file)."""
    return pathlib.Path(run_dir) / f"eval-{int(checkpoint)}-{int(seed)}-{int(episodes)}.json"


def save_eval(run_dir: str | pathlib.Path, result: dict, checkpoint: int) -> tuple[pathlib.Path, dict]:
    """Writes one evaluation (:func:`ganmpc_jax.evaluate.record`, whose ``seed`` and ``episodes``
    name the file) at :func:`eval_path`, stamped with the checkpoint, device, package versions and
    date, through a temporary file so that a cut write leaves no partial record; returns
    ``(path, the record as written)``."""
    rec = dict(result, checkpoint=int(checkpoint), device=str(jax.devices()[0].device_kind), versions=versions(),
               date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"))
    path = eval_path(run_dir, checkpoint, rec["seed"], rec["episodes"])
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(rec, indent=1, sort_keys=True) + "\n")
    tmp.replace(path)
    return path, rec


def load_trained(folders: list[pathlib.Path], models, hparams: HParams, data: DemoData):
    """The runs that :func:`save_trained` wrote into ``folders`` (of one configuration), stacked:
    ``(states (S, ...), metrics {name: (S, iterations)}, [each trained.json])``; ``None`` unless
    every folder is complete."""
    if not all((pathlib.Path(f) / "trained.json").is_file() for f in folders):
        return None
    like = abstract_state(models, hparams, data)
    states, metrics, info = [], [], []
    for f in map(pathlib.Path, folders):
        states.append(checkpoint.restore(f / "checkpoints", like, models.config.n_mpc)[1])
        metrics.append(json.loads((f / "metrics.json").read_text()))
        info.append(json.loads((f / "trained.json").read_text()))
    stacked = jax.tree.map(lambda *xs: jnp.stack(xs), *states)
    return stacked, {k: np.asarray([m[k] for m in metrics]) for k in metrics[0]}, info


class PolicyFns(NamedTuple):
    """A trained policy as pure functions.

    Attributes:
      init: ``init(obs (n,)) -> carry``.
      act: ``act(carry, obs (n,)) -> (carry, action (m,))``, jit-able; actions in [-1, 1].
      config: the run's :class:`TrainConfig`.
    """

    init: Callable[[jax.Array], Any]
    act: Callable[[Any, jax.Array], tuple[Any, jax.Array]]
    config: TrainConfig


def load_policy(run_dir: str | pathlib.Path, step: int | None = None) -> PolicyFns:
    """The trained MPC (or BC) policy of a run folder as pure functions.

    Example::

        policy = ganmpc_jax.load_policy("runs/pendulum")
        act = jax.jit(policy.act)
        carry = policy.init(obs)
        carry, action = act(carry, obs)

    The carry is the receding-horizon policy's (:class:`ganmpc_jax.agent.MPCCarry`): the previous
    plan, shifted, which warm-starts the next solve when the run's ``mpc_guess`` is ``warm``, and
    the steps taken. Start each episode from ``init``.
    """
    resolved, models, hparams, _, _, _, state = load_state(run_dir, step)
    policy = policy_of(state, hparams)
    start, actor = make_receding_actor(models)

    def init(obs):
        del obs
        return start()

    def act(carry, obs):
        return actor(policy, carry, jnp.asarray(obs, jnp.float32))

    return PolicyFns(init, act, models.config)
