"""dm_control cartpole-balance (one pole, smooth reward).

Observation ``(5,)``: ``position`` = cart position and the pole frame's ``(zz, xz)`` rotation
entries, then ``velocity`` = ``(cart velocity, pole angular velocity)``. Reward: dm_control's
``upright * small_control * small_velocity * centered``. Initial state: cart uniform in
``[-0.1, 0.1]``, pole angle uniform in ``[-0.034, 0.034]``, velocities ``0.01 * N(0, 1)``.

Physics keywords (multipliers): ``pole_mass`` and ``cart_mass`` scale the body's mass and
inertia; ``cart_size`` scales the cart geom's size (and its bounding radius and box), mass kept.
The cart only slides and contacts are disabled, so ``cart_size`` changes no dynamics of this
model; it is kept because the paper varies it.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
from mujoco import mjx

from ganmpc_jax.envs import _edits
from ganmpc_jax.envs.base import Task
from ganmpc_jax.envs.rewards import tolerance

__all__ = ["TASK"]

_POLE = 2  # body id of "pole_1" (checked in `_edit`)


def _edit(model: mujoco.MjModel, *, pole_mass: float, cart_mass: float, cart_size: float) -> None:
    assert _edits.obj_id(model, mujoco.mjtObj.mjOBJ_BODY, "pole_1") == _POLE
    _edits.scale_body_mass(model, "pole_1", pole_mass)
    _edits.scale_body_mass(model, "cart", cart_mass)
    g = _edits.obj_id(model, mujoco.mjtObj.mjOBJ_GEOM, "cart")
    model.geom_size[g] *= cart_size
    model.geom_rbound[g] *= cart_size
    model.geom_aabb[g, 3:] *= cart_size


def _initial_state(key: jax.Array, m: mjx.Model) -> tuple[jax.Array, jax.Array]:
    key_cart, key_pole, key_vel = jax.random.split(key, 3)
    qpos = jnp.concatenate([
        jax.random.uniform(key_cart, (1,), minval=-0.1, maxval=0.1),
        jax.random.uniform(key_pole, (m.nv - 1,), minval=-0.034, maxval=0.034),
    ])
    return qpos, 0.01 * jax.random.normal(key_vel, (m.nv,))


def _observe(m: mjx.Model, d: mjx.Data) -> tuple[jax.Array, jax.Array, dict[str, jax.Array]]:
    del m
    cart = d.qpos[0]
    zz, xz = d.xmat[_POLE:, 2, 2], d.xmat[_POLE:, 0, 2]
    obs = jnp.concatenate([cart[None], jnp.stack([zz, xz], axis=-1).ravel(), d.qvel])
    upright = (zz + 1.0) / 2.0
    centered = (1.0 + tolerance(cart, margin=2.0)) / 2.0
    small_control = tolerance(d.ctrl, margin=1.0, value_at_margin=0.0, sigmoid="quadratic")[0]
    small_control = (4.0 + small_control) / 5.0
    small_velocity = (1.0 + tolerance(d.qvel[1:], margin=5.0).min()) / 2.0
    reward = upright.mean() * small_control * small_velocity * centered
    return obs, reward, {}


TASK = Task(
    name="cartpole",
    xml="cartpole.xml",
    edit=_edit,
    probes=({"pole_mass": 2.0}, {"cart_mass": 2.0}, {"cart_size": 2.0}),
    observation_layout={"position": (0, 3), "velocity": (3, 5)},
    initial_state=_initial_state,
    settle_steps=0,
    refresh=mjx.kinematics,
    observe=_observe,
)
