"""dm_control cheetah-run.

Observation ``(17,)``: ``position`` = ``qpos[1:]`` (all but the horizontal position), then
``velocity`` = ``qvel``. Reward: ``tolerance(speed, (10, inf), margin=10, linear, 0)``, i.e.
``clip(speed / 10, 0, 1)``, where speed is the torso subtree's linear x velocity (its sensor,
which divides the subtree's momentum by its mass). Initial state: the six leg joints uniform in
their ranges, at rest, then 200 zero-control steps (see `DmControlEnv.reset`).

Physics keywords: ``torso_mass`` (a multiplier of the torso body's mass and inertia) and
``broken_ankle`` in ``{None, "front", "back", "front_limp", "back_limp"}``. ``"front"``/``"back"``:
that foot joint (``ffoot``/``bfoot``) loses its spring (joint stiffness 0) and keeps its motor and
damping, the paper's ``F0``/``B0`` (a multiplier 0 of the foot's stiffness, as the authors' code
edits it). ``"front_limp"``/``"back_limp"``: the motor goes too (actuator gear 0), so the foot only
swings passively; a harsher imitator than the paper's (BENCHMARKS.md, "Cheetah: what a broken ankle
is"). The action stays 6-D either way.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from ganmpc_jax.envs import _edits
from ganmpc_jax.envs.base import Task
from ganmpc_jax.envs.rewards import tolerance

__all__ = ["TASK"]

_RUN_SPEED = 10.0
_ANKLES = {"front": "ffoot", "back": "bfoot"}  # a "_limp" ankle is the same joint


def _edit(model: mujoco.MjModel, *, torso_mass: float, broken_ankle: str | None) -> None:
    _edits.scale_body_mass(model, "torso", torso_mass)
    if broken_ankle is not None:
        name = _ANKLES[broken_ankle.removesuffix("_limp")]
        model.jnt_stiffness[_edits.obj_id(model, mujoco.mjtObj.mjOBJ_JOINT, name)] = 0.0
        if broken_ankle.endswith("_limp"):
            model.actuator_gear[_edits.obj_id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name), 0] = 0.0


def _initial_state(key: jax.Array, m: mjx.Model) -> tuple[jax.Array, jax.Array]:
    # dm_control draws every limited joint in its range; the root joints stay at qpos0 (zero).
    limited = np.flatnonzero(np.asarray(m.jnt_limited) == 1)
    lower, upper = m.jnt_range[limited, 0], m.jnt_range[limited, 1]
    draw = jax.random.uniform(key, (limited.size,), minval=lower, maxval=upper)
    qpos = jnp.asarray(m.qpos0).at[limited].set(draw)  # nq == njnt: one qpos per joint
    return qpos, jnp.zeros((m.nv,))


def _refresh(m: mjx.Model, d: mjx.Data) -> mjx.Data:
    d = mjx.kinematics(m, d)
    d = mjx.com_pos(m, d)
    d = mjx.com_vel(m, d)
    return mjx.sensor_vel(m, d)  # the torso_subtreelinvel sensor


def _observe(m: mjx.Model, d: mjx.Data) -> tuple[jax.Array, jax.Array, dict[str, jax.Array]]:
    del m
    speed = d.sensordata[0]
    obs = jnp.concatenate([d.qpos[1:], d.qvel])
    reward = tolerance(speed, (_RUN_SPEED, float("inf")), margin=_RUN_SPEED, sigmoid="linear", value_at_margin=0.0)
    return obs, reward, {"speed": speed}


TASK = Task(
    name="cheetah",
    xml="cheetah.xml",
    edit=_edit,
    probes=({"torso_mass": 2.0}, {"broken_ankle": "front"}, {"broken_ankle": "back_limp"}),
    observation_layout={"position": (0, 8), "velocity": (8, 17)},
    initial_state=_initial_state,
    settle_steps=200,
    refresh=_refresh,
    observe=_observe,
)
