"""Tests of ganmpc_jax.envs: API, bad input, rewards, and parity with dm_control (pendulum, cartpole,
cheetah). Compiled shapes are kept few:
one batched step per task serves parity, and small fixed batches serve the rest.
"""

from __future__ import annotations

import functools
import logging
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
BATCH = {"pendulum": 30, "cartpole": 30, "cheetah": 12}  # the one compiled batch size per task
PARITY_VARIANTS = {  # default physics and >= 2 variants each; varied keywords span the paper's range
    "pendulum": [{}, {"pole_mass": 2.0}, {"pole_mass": 4.0}],
    "cartpole": [{}, {"pole_mass": 2.0, "cart_mass": 0.5}, {"pole_mass": 4.0, "cart_mass": 3.0, "cart_size": 2.0}],
}

# --------------------------------------------------------------------------------------------
# dm_control reference: the same edit, written independently of envs/ from the wording.


def dm_variant(task: str, seed: int = 0, **physics):
    """A dm_control env of ``task`` with ``physics`` applied to its MjModel, mj_setConst, then reset.

    The reset draws its initial state from ``np.random.RandomState(seed)``.
    """
    env = suite.load(*DM_NAMES[task], task_kwargs={"random": seed})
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
        broken = physics.get("broken_ankle")
        if broken:
            ankle = {"front": "ffoot", "back": "bfoot"}[broken.removesuffix("_limp")]
            named.jnt_stiffness[ankle] = 0.0
            if broken.endswith("_limp"):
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


@functools.cache
def compiled(task: str):
    """The few compiled functions of ``task`` that all tests share (each compiles once per shape).

    Returns:
      ``(env, reset, reset_to, step)``: ``reset(keys, physics)``, ``reset_to(qpos, qvel, physics)``
      and ``step(states, actions, physics)``, jitted and vmapped over a leading batch axis of all
      arguments. (Jit the resets too: arrays made by eager calls are uncommitted, and a jitted
      step compiles once more for them.)
    """
    env = envs.make(task)
    return env, jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.reset_to)), jax.jit(jax.vmap(env.step))


def repeat(physics, n):
    """Each variant of a stacked `PhysicsParams` ``n`` times in a row: (V, ...) -> (V * n, ...)."""
    return jax.tree_util.tree_map(lambda x: jnp.repeat(x, n, axis=0), physics)


def parity(task, variants, qpos, qvel, actions):
    """Ours and dm_control's one-step results for every variant; arrays (V * B, ...).

    Ours runs in calls of ``BATCH[task]`` states, the batch shape that the other tests reuse.
    """
    env, _, reset_to, step = compiled(task)
    n = len(variants)
    tile = lambda x: np.tile(x, (n,) + (1,) * (x.ndim - 1))
    p = repeat(envs.stack([envs.physics_params(task, **v) for v in variants]), len(qpos))
    args = (tile(qpos), tile(qvel), tile(actions), p)
    chunk = BATCH[task]
    assert (n * len(qpos)) % chunk == 0
    parts = []
    for i in range(0, n * len(qpos), chunk):
        q, v, a, pc = jax.tree_util.tree_map(lambda x: x[i:i + chunk], args)
        parts.append(step(reset_to(q, v, pc), a, pc))
    ours = jax.tree_util.tree_map(lambda *xs: jnp.concatenate(xs), *parts)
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


def test_brax_training_wrappers_accept_env():
    """brax's own training wrappers (vmap, episode limit, auto-reset) trace our env unchanged."""
    from brax.envs.wrappers import training

    env = envs.make("pendulum")
    wrapped = training.wrap(env, episode_length=env.episode_length)
    s0 = jax.eval_shape(wrapped.reset, jax.random.split(jax.random.PRNGKey(0), 4))  # brax uses raw keys
    s1 = jax.eval_shape(wrapped.step, s0, jnp.zeros((4, env.action_size)))
    assert s1.obs.shape == (4, env.observation_size) and s1.reward.shape == (4,)
    assert jax.tree_util.tree_structure(s0) == jax.tree_util.tree_structure(s1)


def test_physics_params_match_dm_control_edit():
    """The fields we put are exactly those of dm_control's model after the same edit + mj_setConst."""
    cases = {
        "pendulum": [{"pole_mass": 3.0}],
        "cartpole": [{"pole_mass": 2.0, "cart_mass": 0.5, "cart_size": 1.5}],
        "cheetah": [{"torso_mass": 2.0, "broken_ankle": "front"}, {"broken_ankle": "back"}, {"broken_ankle": "front_limp"}],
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
    # A broken ankle (the paper's F0) loses its spring and keeps its motor; a limp one loses both.
    default_gear = float(default.fields["actuator_gear"][5, 0])
    front = envs.physics_params("cheetah", broken_ankle="front")
    assert float(front.fields["jnt_stiffness"][8]) == 0.0 and float(default.fields["jnt_stiffness"][8]) > 0.0
    assert float(front.fields["actuator_gear"][5, 0]) == default_gear > 0.0
    limp = envs.physics_params("cheetah", broken_ankle="front_limp")
    assert float(limp.fields["actuator_gear"][5, 0]) == 0.0 and float(limp.fields["jnt_stiffness"][8]) == 0.0
    assert float(limp.fields["actuator_acc0"][5]) == 0.0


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
        ("cheetah", {"broken_ankle": "left"}, r"broken_ankle must be one of \[None, 'front', 'back', 'front_limp', 'back_limp'\]"),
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
    got, ref = parity("pendulum", PARITY_VARIANTS["pendulum"], qpos, qvel, actions)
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
    got, ref = parity("cartpole", PARITY_VARIANTS["cartpole"], qpos, qvel, actions)
    np.testing.assert_allclose(got["qpos"], ref["qpos"], atol=1e-5)
    np.testing.assert_allclose(got["qvel"], ref["qvel"], atol=1e-5)
    np.testing.assert_allclose(got["obs"], ref["obs"], atol=1e-4)
    np.testing.assert_allclose(got["reward"], ref["reward"], atol=1e-4)
    assert np.abs(got["qvel"][N_STATES:2 * N_STATES] - got["qvel"][:N_STATES]).max() > 1e-3


@pytest.mark.parametrize("task", ["pendulum", "cartpole"])
def test_reset_distribution(task):
    """Initial states drawn in dm_control's ranges (270 draws)."""
    env, reset, _, _ = compiled(task)
    b = BATCH[task]  # the shared compiled batch, 9 calls
    p = repeat(envs.stack([env.physics]), b)
    keys = jax.random.split(jax.random.key(1), 9 * b).reshape(9, b)
    states = jax.tree_util.tree_map(lambda *xs: jnp.concatenate(xs), *[reset(k, p) for k in keys])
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



@pytest.mark.parametrize("task", ["pendulum"])
def test_vmap_over_variants_equals_separate_envs(task):
    """A variant stepped inside the stacked vmap equals its own env (its physics as constants).

    One task suffices for the mechanism (the same `PhysicsParams.apply` for all tasks), and a
    separate env costs a compile; the parity tests check every task's stacked variants against
    separate dm_control envs.
    """
    env, reset, _, step = compiled(task)
    variants = PARITY_VARIANTS[task]
    n = len(variants)
    b = BATCH[task] // n
    keys = jax.random.split(jax.random.key(2), n * b)
    p = repeat(envs.stack([envs.physics_params(task, **v) for v in variants]), b)
    states = reset(keys, p)
    actions = jax.random.uniform(jax.random.key(3), (n * b, env.action_size), minval=-1, maxval=1)
    together = step(states, actions, p)
    alone_env = envs.make(task, **variants[-1])
    sl = slice((n - 1) * b, n * b)
    mine = jax.tree_util.tree_map(lambda x: x[sl], states)
    alone = jax.jit(jax.vmap(alone_env.step))(mine, actions[sl])
    for got, want in [(together.pipeline_state.qvel[sl], alone.pipeline_state.qvel), (together.obs[sl], alone.obs),
                      (together.reward[sl], alone.reward)]:
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("task", ["pendulum", pytest.param("cartpole", marks=pytest.mark.slow)])  # cartpole: ~50 s
def test_long_random_rollouts_stay_finite(task):
    """A full episode of uniform random actions for 10 seeds of each parity variant."""
    env, reset, _, step = compiled(task)
    variants = PARITY_VARIANTS[task]
    n = len(variants)
    b = BATCH[task] // n
    p = repeat(envs.stack([envs.physics_params(task, **v) for v in variants]), b)
    states = reset(jax.random.split(jax.random.key(4), n * b), p)
    actions = np.random.default_rng(5).uniform(-1, 1, (env.episode_length, n * b, env.action_size)).astype(np.float32)
    low, high = jnp.inf, -jnp.inf
    for a in actions:  # the compiled parity step, so no new compile; no host sync inside
        states = step(states, a, p)
        low, high = jnp.minimum(low, states.reward.min()), jnp.maximum(high, states.reward.max())
    assert 0.0 <= float(low) <= float(high) <= 1.0
    leaves = jax.tree_util.tree_leaves(states)
    assert all(np.isfinite(np.asarray(x)).all() for x in leaves if jnp.issubdtype(x.dtype, jnp.floating))


# --------------------------------------------------------------------------------------------
# Cheetah: parity of one step and of the settling reset; long rollouts of the paper's imitators.

CHEETAH_VARIANTS = [{}, {"torso_mass": 2.0, "broken_ankle": "front"}, {"torso_mass": 1.5, "broken_ankle": "back"}]
PAPER_CHEETAHS = [{"torso_mass": m, "broken_ankle": a} for m in (1.0, 1.25, 1.5, 2.0) for a in (None, "front", "back")]


def cheetah_states(n: int, seed: int):
    """``n`` states from a dm_control cheetah under uniform random actions, every 5th step."""
    env = dm_variant("cheetah", seed=seed)
    rng = np.random.default_rng(seed)
    qpos, qvel = [], []
    for i in range(5 * n):
        env.step(rng.uniform(-1.0, 1.0, 6))
        if i % 5 == 4:
            qpos.append(env.physics.data.qpos.copy())
            qvel.append(env.physics.data.qvel.copy())
    return np.asarray(qpos), np.asarray(qvel)


def assert_close_scaled(got, want, tol, what):
    """|got - want| <= tol * max(1, the largest |want| of that column)."""
    scale = np.maximum(1.0, np.abs(want).max(axis=0))
    err = np.abs(got - want) / scale
    assert err.max() <= tol, f"{what}: max scaled error {err.max():.2e} > {tol} at {np.unravel_index(err.argmax(), err.shape)}"


def test_cheetah_model_is_dm_controls_without_the_deprecated_attribute(capfd, caplog):
    """cheetah.xml's `settotalmass` (deprecated in MuJoCo 4, a warning at every compile) is applied to
    the compiled model instead: every numeric array equals dm_control's compile of the file."""
    from ganmpc_jax.envs import base

    capfd.readouterr()
    with caplog.at_level(logging.WARNING):  # MuJoCo's warnings go through `logging` (or stderr)
        ours = base._load_model_cached.__wrapped__("cheetah.xml")
    assert "settotalmass" not in caplog.text + "".join(capfd.readouterr())
    ref = suite.load("cheetah", "run").physics.model.ptr
    compared = 0
    for name in dir(ref):
        value = getattr(ref, name, None) if not name.startswith("_") else None
        if isinstance(value, np.ndarray) and value.dtype.kind in "fiu":
            np.testing.assert_array_equal(getattr(ours, name), value, err_msg=name)
            compared += 1
    assert compared > 100 and float(ours.body_mass.sum()) == pytest.approx(14.0, rel=1e-6)


@pytest.mark.slow
def test_cheetah_parity():
    rng = np.random.default_rng(6)
    qpos, qvel = cheetah_states(N_STATES, seed=6)
    actions = rng.uniform(-1.0, 1.0, (N_STATES, 6))
    got, ref = parity("cheetah", CHEETAH_VARIANTS, qpos, qvel, actions)
    assert_close_scaled(got["qpos"], ref["qpos"], 2e-3, "qpos")
    assert_close_scaled(got["qvel"], ref["qvel"], 2e-3, "qvel")
    assert_close_scaled(got["obs"], ref["obs"], 2e-3, "obs")
    np.testing.assert_allclose(got["reward"], ref["reward"], atol=2e-3)
    assert np.abs(got["qvel"][N_STATES:2 * N_STATES] - got["qvel"][:N_STATES]).max() > 1e-2


@functools.cache
def settled_paper_cheetahs():
    """Ours and dm_control's initial states of the paper's 12 cheetahs, from dm_control's draws."""
    env = envs.make("cheetah")
    limited = env.mj_model.jnt_limited == 1
    lower, upper = env.mj_model.jnt_range[limited].T
    draws, want = [], {"qpos": [], "qvel": [], "obs": []}
    for seed, v in enumerate(PAPER_CHEETAHS, start=10):
        q = env.mj_model.qpos0.copy()
        q[limited] = np.random.RandomState(seed).uniform(lower, upper)  # dm_control's first draw
        draws.append(q)
        dm = dm_variant("cheetah", seed=seed, **v)  # its reset settles from that draw
        assert dm.physics.data.time == 0.0
        want["qpos"].append(dm.physics.data.qpos.copy())
        want["qvel"].append(dm.physics.data.qvel.copy())
        want["obs"].append(np.concatenate([np.ravel(x) for x in dm.task.get_observation(dm.physics).values()]))
    p = envs.stack([envs.physics_params("cheetah", **v) for v in PAPER_CHEETAHS])
    states = jax.jit(jax.vmap(env.reset_from_draw))(np.asarray(draws), np.zeros((len(draws), env.mj_model.nv)), p)
    return states, p, {k: np.asarray(x) for k, x in want.items()}


@pytest.mark.slow
def test_cheetah_reset_matches_dm_control_settling():
    """From dm_control's own joint draw, our 200-step settling reaches dm_control's initial state."""
    states, _, want = settled_paper_cheetahs()
    assert_close_scaled(np.asarray(states.pipeline_state.qpos), want["qpos"], 2e-3, "settled qpos")
    assert_close_scaled(np.asarray(states.pipeline_state.qvel), want["qvel"], 2e-3, "settled qvel")
    assert_close_scaled(np.asarray(states.obs), want["obs"], 2e-3, "settled obs")
    assert not np.asarray(states.pipeline_state.time).any()


@pytest.mark.slow  # 1000 steps of 12 MJX cheetahs, one call per step: about 3 min of CI's 15
def test_cheetah_long_random_rollouts_stay_finite():
    """A full episode of uniform random actions for each of the paper's 12 cheetah imitators."""
    env, _, _, step = compiled("cheetah")
    states, p, _ = settled_paper_cheetahs()
    actions = np.random.default_rng(8).uniform(-1, 1, (env.episode_length, len(PAPER_CHEETAHS), 6)).astype(np.float32)
    for a in actions:  # the batch shape of the parity test: no new compile
        states = step(states, a, p)
    leaves = jax.tree_util.tree_leaves(states)
    assert all(np.isfinite(np.asarray(x)).all() for x in leaves if jnp.issubdtype(x.dtype, jnp.floating))
    assert np.abs(np.asarray(states.pipeline_state.qpos[:, 0])).max() > 0.1  # it moved


def test_a_task_whose_edit_disagrees_with_its_declared_physics_fails():
    """The keywords live in configs/<task>.json; the env module's edit must take exactly those."""
    import dataclasses

    good = envs.get_task("pendulum")

    def edit(model, *, pole_mass, pole_length):
        del model, pole_mass, pole_length

    with pytest.raises(ValueError, match=r"edit takes physics keywords \['pole_length', 'pole_mass'\].*declares \['pole_mass'\]"):
        dataclasses.replace(good, edit=edit)
    assert envs.get_task("cheetah").choices == {"broken_ankle": (None, "front", "back", "front_limp", "back_limp")}
    assert envs.get_task("cartpole").multipliers == ("pole_mass", "cart_mass", "cart_size")
