"""dm_control pendulum-swingup.

Observation ``(3,)``: ``orientation`` = the pole frame's ``(zz, xz)`` rotation entries, then
``velocity`` = the hinge's angular velocity. Reward: 1 while the pole is within 8 degrees of
upright (``tolerance(zz, (cos 8 deg, 1))``), else 0. Initial state: hinge angle uniform in
``[-pi, pi)``, at rest. Physics keyword: ``pole_mass``, a multiplier of the pole body's mass (and
inertia).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import mujoco
from mujoco import mjx

from ganmpc_jax.envs import _edits
from ganmpc_jax.envs.base import Task
from ganmpc_jax.envs.rewards import tolerance

__all__ = ["TASK"]

_COSINE_BOUND = math.cos(math.radians(8.0))
_POLE = 1  # body id of "pole" (checked in `_edit`)


def _edit(model: mujoco.MjModel, *, pole_mass: float) -> None:
    assert _edits.obj_id(model, mujoco.mjtObj.mjOBJ_BODY, "pole") == _POLE
    _edits.scale_body_mass(model, "pole", pole_mass)


def _initial_state(key: jax.Array, m: mjx.Model) -> tuple[jax.Array, jax.Array]:
    qpos = jax.random.uniform(key, (m.nq,), minval=-jnp.pi, maxval=jnp.pi)
    return qpos, jnp.zeros((m.nv,))


def _observe(m: mjx.Model, d: mjx.Data) -> tuple[jax.Array, jax.Array, dict[str, jax.Array]]:
    del m
    zz, xz = d.xmat[_POLE, 2, 2], d.xmat[_POLE, 0, 2]
    obs = jnp.stack([zz, xz, d.qvel[0]])
    return obs, tolerance(zz, (_COSINE_BOUND, 1.0)), {}


TASK = Task(
    name="pendulum",
    xml="pendulum.xml",
    edit=_edit,
    probes=({"pole_mass": 2.0},),
    observation_layout={"orientation": (0, 2), "velocity": (2, 3)},
    initial_state=_initial_state,
    settle_steps=0,
    refresh=mjx.kinematics,
    observe=_observe,
)
