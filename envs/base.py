"""dm_control tasks in MJX: loading the MJCF, physics variants, and the brax-style environment.

Notation: ``nq``/``nv``/``nu`` are the sizes of ``qpos``/``qvel``/``ctrl``; ``O`` is the
observation size; ``B`` a batch of variants or states.

How a variant is made (the only way that matches dm_control): the task's host-side edit of a copy
of the ``mujoco.MjModel`` (for example ``body_mass`` and ``body_inertia`` of one body times a
multiplier), then ``mujoco.mj_setConst`` to recompute MuJoCo's derived constants
(``body_subtreemass``, ``*_invweight0``, ``actuator_acc0``, ``dof_M0``, ...), then the fields of
that model which any variant of the task may change, as arrays: a `PhysicsParams`. Replacing
those fields of one shared ``mjx.Model`` gives the variant, so every variant of a task shares one
compiled step and a batch of them can be vmapped.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import functools
import importlib.util
import inspect
import io
import pathlib
import re
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from flax import struct


def _check_mujoco_pair() -> None:
    """mujoco-mjx 3.x reads ``MjModel`` fields (``geom_solmix``, ...) that mujoco 4.1 removed: the pair
    then fails deep inside ``mjx.put_model``. Say so at import, with the fix."""
    import importlib.metadata

    try:
        mjx_version = importlib.metadata.version("mujoco-mjx")
    except importlib.metadata.PackageNotFoundError:
        return
    if mjx_version.startswith("3.") and not hasattr(mujoco.MjModel, "geom_solmix"):
        raise ImportError(f"mujoco {mujoco.__version__} does not work with mujoco-mjx {mjx_version} (mjx reads "
                          "MjModel.geom_solmix, which this mujoco lacks); install the tested pair: "
                          "pip install 'mujoco>=4.0.1,<4.1' 'mujoco-mjx>=3.17,<4'")


_check_mujoco_pair()

# mujoco.mjx prints "Failed to import warp: ..." to *stdout* on import when its optional Warp backend
# is absent (we use MJX's JAX implementation); that would mix into a command's output. Those two
# lines are dropped; anything else printed during the import goes to stderr.
with contextlib.redirect_stdout(io.StringIO()) as _import_stdout:
    from brax.envs.base import Env, State
    from mujoco import mjx
for _line in _import_stdout.getvalue().splitlines():
    if not re.match(r"Failed to import (mujoco_)?warp\b", _line):
        print(_line, file=sys.stderr)

from ganmpc_jax import settings

__all__ = [
    "PhysicsParams",
    "Task",
    "DmControlEnv",
    "load_model",
    "suite_dir",
    "edit_model",
    "physics_params",
    "stack",
    "EPISODE_LENGTH",
]

EPISODE_LENGTH = 1000
"""Control steps per episode: dm_control's time limit over its control timestep for all three tasks."""

ObserveFn = Callable[[mjx.Model, mjx.Data], tuple[jax.Array, jax.Array, dict[str, jax.Array]]]


@struct.dataclass
class PhysicsParams:
    """The ``mjx.Model`` fields that the physics variants of one task change.

    Attributes:
      fields: ``mjx.Model`` field name -> array of that field's shape (plus leading batch axes
        after `stack`), for example ``body_mass: (nbody,)``, ``body_inertia: (nbody, 3)``. The set
        of names is fixed per task, so all variants of a task have the same pytree structure.
    """

    fields: dict[str, jax.Array]

    def apply(self, model: mjx.Model) -> mjx.Model:
        """Returns ``model`` with these fields replaced (unbatched params only)."""
        return model.replace(**self.fields)


@dataclasses.dataclass(frozen=True, eq=False)  # hashed by identity (for caching)
class Task:
    """One dm_control task: its MJCF, physics keywords, initial state, observation and reward.

    Attributes:
      name: our task name, e.g. ``"cheetah"``.
      xml: the MJCF file name in ``dm_control/suite``.
      edit: ``edit(model, **physics)`` edits a ``mujoco.MjModel`` in place (before ``mj_setConst``);
        receives every physics keyword, validated, as a keyword-only argument. The keywords and
        their allowed values are declared in ``configs/<name>.json`` (``physics``; JAX-free, so the
        CLI builds its flags from it): ``multipliers`` and ``choices`` read them, and building a
        ``Task`` whose ``edit`` takes other keywords fails.
      probes: keyword settings, one per entry, that between them change every field any variant
        can change; used once to find the fields a `PhysicsParams` of this task holds.
      observation_layout: observation key -> ``(start, stop)`` in the flat observation, in
        dm_control's key order.
      initial_state: ``initial_state(key, model) -> (qpos (nq,), qvel (nv,))``, dm_control's draw.
      settle_steps: zero-control physics steps after the draw (dm_control's cheetah: 200).
      refresh: ``refresh(model, data) -> data`` brings the position/velocity-dependent fields
        that `observe` reads up to date with ``qpos``/``qvel`` (after ``mjx.step`` they still
        describe the state before the step).
      observe: ``observe(model, data) -> (obs (O,), reward (), metrics)``, from refreshed data.
    """

    name: str
    xml: str
    edit: Callable[..., None]
    probes: tuple[Mapping[str, Any], ...]
    observation_layout: Mapping[str, tuple[int, int]]
    initial_state: Callable[[jax.Array, mjx.Model], tuple[jax.Array, jax.Array]]
    settle_steps: int
    refresh: Callable[[mjx.Model, mjx.Data], mjx.Data]
    observe: ObserveFn

    def __post_init__(self) -> None:
        declared = set(settings.physics_spec(self.name))
        takes = {n for n, p in inspect.signature(self.edit).parameters.items() if p.kind is p.KEYWORD_ONLY}
        if takes != declared:
            raise ValueError(f"task {self.name!r}: edit takes physics keywords {sorted(takes)} but "
                             f"configs/{self.name}.json declares {sorted(declared)}")

    @property
    def multipliers(self) -> tuple[str, ...]:
        """Names of the multiplier keywords (default 1.0), as ``configs/<name>.json`` declares them."""
        return tuple(k for k, v in settings.physics_spec(self.name).items() if v is None)

    @property
    def choices(self) -> dict[str, tuple[Any, ...]]:
        """Categorical keywords -> allowed values (the first is the default)."""
        return {k: v for k, v in settings.physics_spec(self.name).items() if v is not None}

    @property
    def keywords(self) -> tuple[str, ...]:
        return self.multipliers + tuple(self.choices)

    @property
    def observation_size(self) -> int:
        return max(stop for _, stop in self.observation_layout.values())


# --------------------------------------------------------------------------------------------
# Loading dm_control's MJCF.


def suite_dir() -> pathlib.Path:
    """The installed ``dm_control/suite`` folder (found without importing dm_control)."""
    spec = importlib.util.find_spec("dm_control")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("dm_control is not installed; it provides the tasks' MJCF files")
    return pathlib.Path(list(spec.submodule_search_locations)[0]) / "suite"


_SETTOTALMASS = re.compile(r'\s+settotalmass="([^"]*)"')


@functools.cache
def _load_model_cached(xml: str) -> mujoco.MjModel:
    folder = suite_dir()
    assets = {f"./common/{p.name}": p.read_bytes() for p in sorted((folder / "common").glob("*.xml"))}
    text = (folder / xml).read_text()
    # MuJoCo 4 deprecates the compiler's `settotalmass` (cheetah.xml's 14 kg) and warns at every
    # compile; the same scaling done on the compiled model gives bit-identical arrays (every numeric
    # field of cheetah's model compared), so the attribute is dropped and applied here instead.
    total = _SETTOTALMASS.search(text)
    if total is not None:
        text = text[: total.start()] + text[total.end():]
    model = mujoco.MjModel.from_xml_string(text, assets)
    if total is not None:
        mujoco.mj_setTotalmass(model, float(total.group(1)))
        mujoco.mj_setConst(model, mujoco.MjData(model))
    # MJX rejects the energy flag (pendulum, cartpole); it only computes mjData.energy, which
    # neither dm_control's tasks nor the dynamics read.
    model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    return model


def load_model(xml: str) -> mujoco.MjModel:
    """A fresh copy of dm_control's model ``xml``, adapted only as MJX needs (energy flag off).

    Args:
      xml: file name in ``dm_control/suite``, e.g. ``"cheetah.xml"``.

    Returns:
      A new ``mujoco.MjModel`` the caller may edit.
    """
    return copy.copy(_load_model_cached(xml))


# --------------------------------------------------------------------------------------------
# Physics keywords and variants.


def validate_physics(task: Task, physics: Mapping[str, Any]) -> dict[str, Any]:
    """Checks physics keywords and fills in defaults (:func:`ganmpc_jax.settings.check_physics`, the
    one check, which the CLI uses too).

    Args:
      task: the task.
      physics: keyword -> value, any subset of ``task.keywords``.

    Returns:
      Every keyword of the task -> its validated value.

    Raises:
      ValueError: an unknown keyword, a multiplier that is not a finite positive number, or a
        categorical value not among those allowed; the message names the keyword and what is allowed.
    """
    return settings.check_physics(task.name, physics)


def edit_model(task: Task, model: mujoco.MjModel, **physics: Any) -> mujoco.MjModel:
    """Edits ``model`` in place into the variant ``physics`` and recomputes derived constants.

    This is the whole definition of a variant: apply it to dm_control's ``physics.model.ptr`` to
    get the same variant in dm_control.

    Args:
      task: the task whose model this is.
      model: a ``mujoco.MjModel`` of that task at dm_control's defaults.
      **physics: the task's physics keywords.

    Returns:
      ``model``, edited.
    """
    task.edit(model, **validate_physics(task, physics))
    mujoco.mj_setConst(model, mujoco.MjData(model))
    return model


@functools.cache
def variant_fields(task: Task) -> tuple[str, ...]:
    """The ``mjx.Model`` fields that some variant of ``task`` changes (sorted).

    Found once per task by comparing the default model with each of ``task.probes``.
    """
    default = edit_model(task, load_model(task.xml))
    mjx_fields = {f.name for f in mjx.Model.fields()}
    names: set[str] = set()
    for probe in task.probes:
        variant = edit_model(task, load_model(task.xml), **probe)
        for name in mjx_fields:
            a, b = getattr(default, name, None), getattr(variant, name, None)
            if isinstance(a, np.ndarray) and a.dtype.kind == "f" and not np.array_equal(a, b):
                names.add(name)
    return tuple(sorted(names))


def physics_params(task: Task, **physics: Any) -> PhysicsParams:
    """The `PhysicsParams` of one variant of ``task``.

    Args:
      task: the task.
      **physics: the task's physics keywords (multipliers of dm_control's defaults, ...).

    Returns:
      Unbatched params; arrays in JAX's default float dtype (float32 unless x64 is enabled).
    """
    model = edit_model(task, load_model(task.xml), **physics)
    return PhysicsParams({name: jnp.asarray(getattr(model, name)) for name in variant_fields(task)})


def stack(params: Sequence[PhysicsParams]) -> PhysicsParams:
    """Stacks variants of one task along a new leading axis ``B``.

    Args:
      params: ``B >= 1`` unbatched `PhysicsParams` of the same task.

    Returns:
      `PhysicsParams` whose arrays have shape ``(B, *field_shape)``.
    """
    params = list(params)
    if not params or not all(isinstance(p, PhysicsParams) for p in params):
        raise ValueError("stack needs a non-empty sequence of PhysicsParams")
    keys = set(params[0].fields)
    if any(set(p.fields) != keys for p in params):
        raise ValueError("stack needs PhysicsParams of one task (their field names differ)")
    return jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *params)


# --------------------------------------------------------------------------------------------
# The environment.


class DmControlEnv(Env):
    """A dm_control task stepped by MJX, behind brax's `Env` interface.

    ``reset``/``step``/``reset_to`` are pure and jit/vmap-able. Each takes an optional traced
    ``physics`` (`PhysicsParams`, unbatched inside a vmap), so that
    ``jax.vmap(env.step, in_axes=(0, 0, 0))(states, actions, stacked)`` steps many variants in one
    compiled call; ``physics=None`` means ``env.physics``. One control step is one physics step
    (dm_control's ``n_sub_steps`` is 1 for these tasks); observations and rewards are computed from
    the state after the step, as dm_control does. Episodes never terminate early (``done`` is 0);
    time limits are the ``episode_length`` that brax's wrappers apply.
    """

    def __init__(
        self,
        task: Task,
        physics: PhysicsParams,
        *,
        solver_iterations: int | None = None,
        ls_iterations: int | None = None,
    ):
        """Builds the env.

        Args:
          task: the task.
          physics: this env's variant (from `physics_params`).
          solver_iterations: if given, caps the constraint solver's iterations (dm_control: 100).
            An optional speed-up that changes the physics; off by default.
          ls_iterations: if given, caps the solver's line-search iterations (dm_control: 50).
        """
        self._task = task
        self._physics = physics
        mj_model = load_model(task.xml)
        if solver_iterations is not None:
            mj_model.opt.iterations = int(solver_iterations)
        if ls_iterations is not None:
            mj_model.opt.ls_iterations = int(ls_iterations)
        self._mj_model = mj_model
        self._model = mjx.put_model(mj_model, impl="jax")
        static = [n for n in physics.fields if isinstance(getattr(self._model, n), np.ndarray)]
        if static:  # a static field cannot be traced, so variants could not share one compile
            raise NotImplementedError(f"variant fields {static} are static in mjx.Model")
        self._data0 = mjx.make_data(self._model, impl="jax")

    # -- brax Env interface -------------------------------------------------------------------

    @property
    def observation_size(self) -> int:
        return self._task.observation_size

    @property
    def action_size(self) -> int:
        return int(self._mj_model.nu)

    @property
    def backend(self) -> str:
        return "mjx"

    # -- our additions ------------------------------------------------------------------------

    @property
    def task(self) -> str:
        """The task name."""
        return self._task.name

    @property
    def physics(self) -> PhysicsParams:
        """This env's variant, used when a call passes ``physics=None``."""
        return self._physics

    @property
    def observation_layout(self) -> dict[str, tuple[int, int]]:
        """dm_control observation key -> ``(start, stop)`` in the flat observation, in its key order."""
        return dict(self._task.observation_layout)

    @property
    def episode_length(self) -> int:
        """Control steps per episode (1000)."""
        return EPISODE_LENGTH

    @property
    def dt(self) -> float:
        """dm_control's control timestep in seconds (one physics step)."""
        return float(self._mj_model.opt.timestep)

    @property
    def mj_model(self) -> mujoco.MjModel:
        """The default ``mujoco.MjModel`` (dm_control's, energy flag off); do not edit it."""
        return self._mj_model

    def model(self, physics: PhysicsParams | None = None) -> mjx.Model:
        """The ``mjx.Model`` of ``physics`` (unbatched; default ``env.physics``)."""
        return (self._physics if physics is None else physics).apply(self._model)

    def reset(self, rng: jax.Array, physics: PhysicsParams | None = None) -> State:
        """Draws an initial state as dm_control does (see `reset_from_draw`).

        Args:
          rng: a PRNG key.
          physics: the variant; default ``env.physics``.

        Returns:
          The initial `State`; ``reward`` 0, ``done`` 0, ``time`` 0.
        """
        qpos, qvel = self._task.initial_state(rng, self.model(physics))
        return self.reset_from_draw(qpos, qvel, physics)

    def reset_from_draw(self, qpos: jax.Array, qvel: jax.Array, physics: PhysicsParams | None = None) -> State:
        """The state that dm_control's episode initialisation reaches from a drawn ``qpos, qvel``.

        For tasks without settling this is `reset_to`. The cheetah settles 200 zero-control
        steps, reproducing dm_control exactly: its first settling step integrates from the drawn
        ``qpos`` with the dynamics computed at the reset pose ``qpos0`` (dm_control's Euler step
        runs ``mj_step2`` on the ``mj_step1`` results of the state before the draw), then the
        clock is set back to 0.

        Args:
          qpos: ``(nq,)`` drawn positions.
          qvel: ``(nv,)`` drawn velocities.
          physics: the variant; default ``env.physics``.

        Returns:
          The initial `State`; ``reward`` 0, ``done`` 0, ``time`` 0.
        """
        m = self.model(physics)
        if not self._task.settle_steps:
            return self._state(m, self._set_state(qpos, qvel))
        if m.opt.integrator != mjx.IntegratorType.EULER:
            raise NotImplementedError("settling is implemented for Euler-integrated tasks only")
        drawn = self._set_state(qpos, qvel)

        def settle(i, d):
            # mjx.step is euler(forward(d)). dm_control's first step computes the dynamics at
            # the reset pose (data0) but integrates from the drawn state; one loop body for
            # both keeps the compile to one step.
            source = jax.tree_util.tree_map(lambda a, b: jnp.where(i == 0, a, b), self._data0, d)
            return mjx.euler(m, mjx.forward(m, source).replace(qpos=d.qpos, qvel=d.qvel))

        data = jax.lax.fori_loop(0, self._task.settle_steps, settle, drawn)
        return self._state(m, data.replace(time=jnp.zeros_like(data.time)))

    def reset_to(self, qpos: jax.Array, qvel: jax.Array, physics: PhysicsParams | None = None) -> State:
        """Starts from a given physics state (no randomisation, no settling).

        Args:
          qpos: ``(nq,)`` generalised positions.
          qvel: ``(nv,)`` generalised velocities.
          physics: the variant; default ``env.physics``.

        Returns:
          The `State`; ``reward`` 0, ``done`` 0, ``time`` 0, zero control.
        """
        return self._state(self.model(physics), self._set_state(qpos, qvel))

    def step(self, state: State, action: jax.Array, physics: PhysicsParams | None = None) -> State:
        """One control step.

        Args:
          state: the current `State`.
          action: ``(nu,)`` controls in ``[-1, 1]`` (MuJoCo clamps them; the cartpole's reward,
            like dm_control's, reads them unclamped).
          physics: the variant; default ``env.physics``.

        Returns:
          The next `State`, with observation, reward and metrics of the state after the step.
        """
        m = self.model(physics)
        data = state.pipeline_state
        data = mjx.step(m, data.replace(ctrl=jnp.asarray(action, data.ctrl.dtype)))
        data = self._task.refresh(m, data)
        obs, reward, metrics = self._task.observe(m, data)
        # Keep metrics that wrappers put in (brax's EpisodeWrapper adds its own): same pytree in and out.
        return state.replace(pipeline_state=data, obs=obs, reward=reward, metrics={**state.metrics, **metrics})

    # -- internals ----------------------------------------------------------------------------

    def _set_state(self, qpos: jax.Array, qvel: jax.Array) -> mjx.Data:
        d = self._data0
        return d.replace(qpos=jnp.asarray(qpos, d.qpos.dtype), qvel=jnp.asarray(qvel, d.qvel.dtype))

    def _state(self, m: mjx.Model, data: mjx.Data) -> State:
        data = self._task.refresh(m, data)
        obs, reward, metrics = self._task.observe(m, data)
        zero = jnp.zeros_like(reward)
        return State(pipeline_state=data, obs=obs, reward=zero, done=zero, metrics=metrics, info={})
