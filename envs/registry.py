"""The task registry: `make(task, **physics)` and `physics_params(task, **physics)`."""

from __future__ import annotations

import importlib
from typing import Any

from ganmpc_jax import settings
from ganmpc_jax.envs import base
from ganmpc_jax.envs.base import DmControlEnv, PhysicsParams, Task

__all__ = ["TASKS", "REGISTRY", "get_task", "make", "physics_params", "physics_keywords"]

# A task is one env module ``ganmpc_jax.envs.<task>`` (its ``TASK``) plus ``configs/<task>.json``;
# the list of tasks is ``ganmpc_jax.settings.TASKS``.
REGISTRY: dict[str, Task] = {t: importlib.import_module(f"ganmpc_jax.envs.{t}").TASK for t in settings.TASKS}
TASKS: tuple[str, ...] = settings.TASKS


def get_task(task: str) -> Task:
    """The `Task` named ``task``; raises ``ValueError`` naming the allowed tasks."""
    if not isinstance(task, str) or task not in REGISTRY:
        raise ValueError(f"unknown task {task!r}; allowed: {', '.join(TASKS)}")
    return REGISTRY[task]


def physics_keywords(task: str) -> tuple[str, ...]:
    """The physics keywords that ``task`` accepts."""
    return get_task(task).keywords


def physics_params(task: str, **physics: Any) -> PhysicsParams:
    """The `PhysicsParams` of one variant: host-side model edit, ``mj_setConst``, then the fields.

    Args:
      task: one of `TASKS`.
      **physics: cartpole ``pole_mass``, ``cart_mass``, ``cart_size``; pendulum ``pole_mass``;
        cheetah ``torso_mass``, ``broken_ankle`` in ``{None, "front", "back"}``. Multipliers of
        dm_control's defaults (finite, > 0; default 1).

    Returns:
      Unbatched `PhysicsParams`; stack several with `stack` to vmap over variants.

    Raises:
      ValueError: an unknown task or keyword, or a bad value; the message says what is allowed.

    Example:
      >>> masses = stack([physics_params("pendulum", pole_mass=m) for m in (1.0, 2.0, 3.0, 4.0)])
    """
    return base.physics_params(get_task(task), **physics)


def make(
    task: str,
    *,
    solver_iterations: int | None = None,
    ls_iterations: int | None = None,
    **physics: Any,
) -> DmControlEnv:
    """The MJX version of a dm_control task, with the given physics.

    Args:
      task: ``"cartpole"`` (cartpole-balance), ``"pendulum"`` (pendulum-swingup) or
        ``"cheetah"`` (cheetah-run).
      solver_iterations: optional cap on the constraint solver's iterations (dm_control: 100).
        Changes the physics; off by default. Static: each value is its own compile.
      ls_iterations: optional cap on the line-search iterations (dm_control: 50).
      **physics: physics keywords, see `physics_params`.

    Returns:
      A `DmControlEnv` (a brax ``Env``) whose ``physics`` is this variant.

    Raises:
      ValueError: an unknown task or keyword, or a bad value; the message says what is allowed.
    """
    spec = get_task(task)
    for name, value in (("solver_iterations", solver_iterations), ("ls_iterations", ls_iterations)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
            raise ValueError(f"{name} must be None or an integer >= 1, got {value!r}")
    return DmControlEnv(
        spec,
        base.physics_params(spec, **physics),
        solver_iterations=solver_iterations,
        ls_iterations=ls_iterations,
    )
