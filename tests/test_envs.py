"""Tests of ganmpc_jax.envs: API, bad input, rewards, and parity with dm_control (pendulum, cartpole).

The cheetah's parity and rollouts are in test_envs_cheetah.py. Compiled shapes are kept few:
one batched step per task serves parity, and small fixed batches serve the rest.
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "disable")  # dm_control's suite imports a renderer otherwise

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from brax.envs.base import Env, State
from dm_control import suite
from dm_control.utils import rewards as dm_rewards

from ganmpc_jax import envs

DM_NAMES = {"cartpole": ("cartpole", "balance"), "pendulum": ("pendulum", "swingup"), "cheetah": ("cheetah", "run")}
N_STATES = 100

# --------------------------------------------------------------------------------------------
# dm_control reference: the same edit, written independently of envs/ from the wording.


def dm_variant(task: str, **physics):
    """A dm_control env of ``task`` with ``physics`` applied to its MjModel, plus mj_setConst."""
    env = suite.load(*DM_NAMES[task], task_kwargs={"random": 0})
    named, model = env.physics.named.model, env.physics.model.ptr

    def scale_body(body, f):
        named.body_mass[body] *= f
        named.body_inertia[body] *= f

    if task == "pendulum":
        scale_body("pole", physics.get("pole_mass", 1.0))
    elif task == "cartpole":
        scale_body("pole_1", physics.get("pole_mass", 1.0))
        scale_body("cart", physics.get("cart_mass", 1.0))
        f = physics.get("cart_size", 1.0)
        named.geom_size["cart"] *= f
        named.geom_rbound["cart"] *= f
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "cart")
        model.geom_aabb[g, 3:] *= f
    elif task == "cheetah":
        scale_body("torso", physics.get("torso_mass", 1.0))
        ankle = {"front": "ffoot", "back": "bfoot", None: None}[physics.get("broken_ankle")]
        if ankle:
            named.jnt_stiffness[ankle] = 0.0
            named.actuator_gear[ankle, 0] = 0.0
    mujoco.mj_setConst(model, env.physics.data.ptr)
    env.reset()
    return env


def dm_one_steps(env, qpos, qvel, actions):
    """One dm_control step from each ``(qpos, qvel)`` with each action; (B, ...) numpy arrays."""
    physics = env.physics
    out = {"qpos": [], "qvel": [], "obs": [], "reward": []}
    for q, v, a in zip(qpos, qvel, actions):
        with physics.reset_context():
            physics.data.qpos[:] = q
            physics.data.qvel[:] = v
        ts = env.step(a)
        out["qpos"].append(physics.data.qpos.copy())
        out["qvel"].append(physics.data.qvel.copy())
        out["obs"].append(np.concatenate([np.ravel(x) for x in ts.observation.values()]))
        out["reward"].append(ts.reward)
    return {k: np.asarray(v) for k, v in out.items()}


def batched_step(env):
    """``(qpos, qvel, actions, physics) -> State`` for a batch, one compile per batch shape."""

    def one(q, v, a, p):
        return env.step(env.reset_to(q, v, p), a, p)

    return jax.jit(jax.vmap(one))


def parity(task, variants, qpos, qvel, actions):
    """Ours and dm_control's one-step results for every variant; arrays (V * B, ...)."""
    env = envs.make(task)
    physics = envs.stack([envs.physics_params(task, **v) for v in variants])
    n = len(variants)
    tile = lambda x: np.tile(x, (n,) + (1,) * (x.ndim - 1))
    p = jax.tree_util.tree_map(lambda x: jnp.repeat(x, len(qpos), axis=0), physics)
    ours = batched_step(env)(tile(qpos), tile(qvel), tile(actions), p)
    ref = [dm_one_steps(dm_variant(task, **v), qpos, qvel, actions) for v in variants]
    ref = {k: np.concatenate([r[k] for r in ref]) for k in ref[0]}
    got = {
        "qpos": np.asarray(ours.pipeline_state.qpos),
        "qvel": np.asarray(ours.pipeline_state.qvel),
        "obs": np.asarray(ours.obs),
        "reward": np.asarray(ours.reward),
    }
    return got, ref


# --------------------------------------------------------------------------------------------
# API.


def test_tasks_and_api():
    assert envs.TASKS == ("cartpole", "pendulum", "cheetah")
    sizes = {"cartpole": (5, 1, 0.01), "pendulum": (3, 1, 0.02), "cheetah": (17, 6, 0.01)}
    layouts = {
        "cartpole": {"position": (0, 3), "velocity": (3, 5)},
        "pendulum": {"orientation": (0, 2), "velocity": (2, 3)},
        "cheetah": {"position": (0, 8), "velocity": (8, 17)},
    }
    for task in envs.TASKS:
        env = envs.make(task)
        assert isinstance(env, Env)
        assert (env.observation_size, env.action_size, env.dt) == sizes[task]
        assert env.episode_length == 1000
        assert env.observation_layout == layouts[task]
        assert isinstance(env.physics, envs.PhysicsParams)
        # dm_control's own observation spec has the same keys, order and sizes.
        spec = suite.load(*DM_NAMES[task]).observation_spec()
        assert list(spec) == list(layouts[task])
        assert [int(np.prod(s.shape)) for s in spec.values()] == [b - a for a, b in layouts[task].values()]
        # reset and step return the same pytree structure and dtypes (brax scans over it).
        key = jax.random.key(0)
        s0 = jax.eval_shape(env.reset, key)
        s1 = jax.eval_shape(env.step, s0, jnp.zeros(env.action_size))
        assert isinstance(s0, State)
        assert jax.tree_util.tree_structure(s0) == jax.tree_util.tree_structure(s1)
        assert jax.tree_util.tree_map(lambda a: (a.shape, a.dtype), s0) == jax.tree_util.tree_map(
            lambda a: (a.shape, a.dtype), s1
        )
        assert s0.obs.shape == (env.observation_size,)


def test_physics_params_match_dm_control_edit():
    """The fields we put are exactly those of dm_control's model after the same edit + mj_setConst."""
    cases = {
        "pendulum": [{"pole_mass": 3.0}],
        "cartpole": [{"pole_mass": 2.0, "cart_mass": 0.5, "cart_size": 1.5}],
        "cheetah": [{"torso_mass": 2.0, "broken_ankle": "front"}, {"broken_ankle": "back"}],
    }
    for task, variants in cases.items():
        for v in variants:
            params = envs.physics_params(task, **v)
            model = dm_variant(task, **v).physics.model.ptr
            for name, value in params.fields.items():
                np.testing.assert_allclose(value, getattr(model, name).astype(np.float32), rtol=1e-6, err_msg=name)
    # Derived constants follow the edit (the cheetah's speed sensor divides by the subtree mass).
    default, heavy = envs.physics_params("cheetah"), envs.physics_params("cheetah", torso_mass=2.0)
    torso_mass = float(default.fields["body_mass"][1])
    assert float(heavy.fields["body_subtreemass"][1]) == pytest.approx(float(default.fields["body_subtreemass"][1]) + torso_mass, rel=1e-6)
    front = envs.physics_params("cheetah", broken_ankle="front")
    assert float(front.fields["actuator_gear"][5, 0]) == 0.0 and float(front.fields["jnt_stiffness"][8]) == 0.0
    assert float(front.fields["actuator_acc0"][5]) == 0.0


def test_stack():
    ps = [envs.physics_params("pendulum", pole_mass=m) for m in (1.0, 2.0, 3.0)]
    stacked = envs.stack(ps)
    assert stacked.fields["body_mass"].shape == (3, 2)
    np.testing.assert_allclose(stacked.fields["body_mass"][:, 1], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="one task"):
        envs.stack([ps[0], envs.physics_params("cartpole")])
    with pytest.raises(ValueError, match="non-empty"):
        envs.stack([])


@pytest.mark.parametrize(
    "task, physics, match",
    [
        ("cartpole", {"pole_mass": 0.0}, "pole_mass.*finite positive"),
        ("cartpole", {"cart_mass": -1.0}, "cart_mass.*finite positive"),
        ("cartpole", {"cart_size": float("nan")}, "cart_size.*finite positive"),
        ("pendulum", {"pole_mass": float("inf")}, "pole_mass.*finite positive"),
        ("pendulum", {"pole_mass": "2"}, "pole_mass.*real number"),
        ("pendulum", {"pole_mas": 2.0}, "pole_mas.*allowed: pole_mass"),
        ("pendulum", {"torso_mass": 2.0}, "torso_mass.*allowed: pole_mass"),
        ("cheetah", {"torso_mass": -2}, "torso_mass.*finite positive"),
        ("cheetah", {"broken_ankle": "left"}, r"broken_ankle must be one of \[None, 'front', 'back'\]"),
        ("cheetah", {"broken_ankle": True}, "broken_ankle must be one of"),
        ("hopper", {}, "unknown task 'hopper'; allowed: cartpole, pendulum, cheetah"),
    ],
)
def test_bad_physics_input(task, physics, match):
    with pytest.raises(ValueError, match=match):
        envs.make(task, **physics)
    with pytest.raises(ValueError, match=match):
        envs.physics_params(task, **physics)


def test_bad_solver_option():
    with pytest.raises(ValueError, match="solver_iterations"):
        envs.make("cheetah", solver_iterations=0)


def test_tolerance_matches_dm_control():
    x = np.linspace(-25.0, 25.0, 1001)
    cases = [
        dict(bounds=(0.0, 0.0), margin=0.0),
        dict(bounds=(-1.0, 2.0), margin=0.0),
        dict(bounds=(math.cos(math.radians(8)), 1.0)),
        dict(bounds=(10.0, float("inf")), margin=10.0, sigmoid="linear", value_at_margin=0.0),
        dict(margin=1.0, sigmoid="quadratic", value_at_margin=0.0),
        *[dict(bounds=(-1.0, 1.0), margin=5.0, sigmoid=s, value_at_margin=0.2) for s in envs.rewards.SIGMOIDS],
    ]
    for kw in cases:
        np.testing.assert_allclose(envs.tolerance(jnp.asarray(x), **kw), dm_rewards.tolerance(x, **kw), atol=1e-6, err_msg=str(kw))


# --------------------------------------------------------------------------------------------
# Parity with dm_control: one step from 100 random states and actions, default and variants.


def test_pendulum_parity():
    rng = np.random.default_rng(0)
    qpos = rng.uniform(-np.pi, np.pi, (N_STATES, 1))
    qvel = rng.uniform(-8.0, 8.0, (N_STATES, 1))
    actions = rng.uniform(-1.0, 1.0, (N_STATES, 1))
    variants = [{}, {"pole_mass": 2.0}, {"pole_mass": 4.0}]
    got, ref = parity("pendulum", variants, qpos, qvel, actions)
    np.testing.assert_allclose(got["qpos"], ref["qpos"], atol=1e-5)
    np.testing.assert_allclose(got["qvel"], ref["qvel"], atol=1e-5)
    np.testing.assert_allclose(got["obs"], ref["obs"], atol=1e-4)
    np.testing.assert_allclose(got["reward"], ref["reward"], atol=1e-4)
    # The mass matters: variants differ from the default by much more than the tolerance.
    assert np.abs(got["qvel"][N_STATES:2 * N_STATES] - got["qvel"][:N_STATES]).max() > 1e-3


def test_cartpole_parity():
    rng = np.random.default_rng(1)
    qpos = np.stack([rng.uniform(-1.8, 1.8, N_STATES), rng.uniform(-np.pi, np.pi, N_STATES)], -1)
    qvel = np.stack([rng.uniform(-3.0, 3.0, N_STATES), rng.uniform(-10.0, 10.0, N_STATES)], -1)
    actions = rng.uniform(-1.1, 1.1, (N_STATES, 1))  # a little outside [-1, 1]: clamped, reward unclamped
    variants = [{}, {"pole_mass": 2.0, "cart_mass": 0.5}, {"pole_mass": 4.0, "cart_mass": 3.0, "cart_size": 2.0}]
    got, ref = parity("cartpole", variants, qpos, qvel, actions)
    np.testing.assert_allclose(got["qpos"], ref["qpos"], atol=1e-5)
    np.testing.assert_allclose(got["qvel"], ref["qvel"], atol=1e-5)
    np.testing.assert_allclose(got["obs"], ref["obs"], atol=1e-4)
    np.testing.assert_allclose(got["reward"], ref["reward"], atol=1e-4)
    assert np.abs(got["qvel"][N_STATES:2 * N_STATES] - got["qvel"][:N_STATES]).max() > 1e-3


@pytest.mark.parametrize("task", ["pendulum", "cartpole"])
def test_reset_distribution(task):
    """Initial states drawn in dm_control's ranges; 256 draws in one compile."""
    env = envs.make(task)
    states = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.key(1), 256))
    qpos, qvel = np.asarray(states.pipeline_state.qpos), np.asarray(states.pipeline_state.qvel)
    if task == "pendulum":
        assert qpos.min() >= -np.pi and qpos.max() < np.pi and qpos.std() > 1.5
        assert not qvel.any()
    else:
        assert np.abs(qpos[:, 0]).max() <= 0.1 and np.abs(qpos[:, 1]).max() <= 0.034
        assert 0.005 < qvel.std() < 0.015
    assert not states.reward.any() and not states.done.any()
    # The observation of a reset state is dm_control's observation of that state.
    ref = dm_variant(task)
    for i in range(3):
        with ref.physics.reset_context():
            ref.physics.data.qpos[:] = qpos[i]
            ref.physics.data.qvel[:] = qvel[i]
        obs = np.concatenate([np.ravel(x) for x in ref.task.get_observation(ref.physics).values()])
        np.testing.assert_allclose(states.obs[i], obs, atol=1e-5)


# --------------------------------------------------------------------------------------------
# Variants in one vmap equal separate envs; long rollouts stay finite.


def _rollout(env, states, actions, physics=None):
    """Scans ``T`` steps; actions ``(T, B, nu)``; returns the final states and rewards ``(T, B)``."""

    def body(s, a):
        s = jax.vmap(env.step)(s, a) if physics is None else jax.vmap(env.step)(s, a, physics)
        return s, s.reward

    return jax.lax.scan(body, states, actions)


@pytest.mark.parametrize("task, variants", [
    ("pendulum", [{"pole_mass": m} for m in (1.0, 2.0, 3.0, 4.0)]),
    ("cartpole", [{}, {"pole_mass": 3.0, "cart_mass": 2.0, "cart_size": 0.5}]),
])
def test_vmap_over_variants_equals_separate_envs(task, variants):
    steps, seeds = 100, 4
    env = envs.make(task)
    stacked = envs.stack([envs.physics_params(task, **v) for v in variants])
    keys = jax.random.split(jax.random.key(2), len(variants) * seeds).reshape(len(variants), seeds)
    actions = jax.random.uniform(jax.random.key(3), (steps, len(variants), seeds, env.action_size), minval=-1, maxval=1)

    # All variants and seeds in one compiled call: (V * S) flat batch.
    flat_p = jax.tree_util.tree_map(lambda x: jnp.repeat(x, seeds, axis=0), stacked)

    @jax.jit
    def together(keys, actions, physics):
        s0 = jax.vmap(env.reset)(keys, physics)
        return _rollout(env, s0, actions, physics)

    final, rewards = together(keys.reshape(-1), actions.reshape(steps, -1, env.action_size), flat_p)
    for i, v in enumerate(variants):
        alone = envs.make(task, **v)
        f = jax.jit(lambda k, a: _rollout(alone, jax.vmap(alone.reset)(k), a))
        final_i, rewards_i = f(keys[i], actions[:, i])
        sl = slice(i * seeds, (i + 1) * seeds)
        np.testing.assert_allclose(final.pipeline_state.qpos[sl], final_i.pipeline_state.qpos, atol=1e-4)
        np.testing.assert_allclose(rewards[:, sl], rewards_i, atol=1e-4)


@pytest.mark.parametrize("task, variants", [
    ("pendulum", [{"pole_mass": m} for m in (0.5, 1.0, 2.0, 3.0, 4.0)]),
    ("cartpole", [{"pole_mass": p, "cart_mass": c, "cart_size": d} for p, c, d in
                  [(1, 1, 1), (2, 1, 1), (1, 3, 1), (1, 1, 2), (4, 0.5, 0.5)]]),
])
def test_long_random_rollouts_stay_finite(task, variants):
    env = envs.make(task)
    stacked = envs.stack([envs.physics_params(task, **v) for v in variants])
    keys = jax.random.split(jax.random.key(4), len(variants))
    actions = jax.random.uniform(jax.random.key(5), (env.episode_length, len(variants), env.action_size), minval=-1, maxval=1)
    run = jax.jit(lambda k, a, p: _rollout(env, jax.vmap(env.reset)(k, p), a, p))
    final, rewards = run(keys, actions, stacked)
    assert np.isfinite(np.asarray(rewards)).all()
    assert all(np.isfinite(np.asarray(x)).all() for x in jax.tree_util.tree_leaves(final) if jnp.issubdtype(x.dtype, jnp.floating))
    assert ((rewards >= 0) & (rewards <= 1)).all()
