"""Tests of ganmpc_jax.losses against hand-worked numbers, and of the optimiser."""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

from ganmpc_jax import losses
from ganmpc_jax.losses import (
    DiscriminatorBatch,
    StateActions,
    StatePairs,
    Trajectories,
    Transitions,
    bc_loss,
    discriminator_loss,
    dynamics_loss,
    generator_loss,
    l2_mpc_s_loss,
    l2_mpc_sa_loss,
    logistic_loss,
    make_optimizer,
    next_state_loss,
    polyak,
    r1_penalty,
)
from ganmpc_jax.models import (
    DiscriminatorConfig,
    DynamicsConfig,
    NextStateConfig,
    PolicyConfig,
    make_discriminator,
    make_dynamics,
    make_next_state,
    make_policy,
)
from ganmpc_jax.normalize import NormStats, TransitionStats

SMALL = (16, 16)


def softplus(v: float) -> float:
    return math.log1p(math.exp(v))


class _Linear(NamedTuple):
    """A discriminator ``l(s) = sum(w * s) + b``, whose input gradient is ``w``."""

    apply: object


LINEAR = _Linear(apply=lambda p, s: jnp.sum(p["w"] * s, axis=(-2, -1)) + p["b"])


def _zero_output_layer(variables, bias):
    inner = dict(variables["params"])
    inner["out"] = {
        "kernel": jnp.zeros_like(inner["out"]["kernel"]),
        "bias": jnp.asarray(bias, inner["out"]["bias"].dtype),
    }
    return {"params": inner}


# --------------------------------------------------------------------------- adversarial


def test_logistic_loss_hand_values():
    real, fake = jnp.array([0.0, 2.0]), jnp.array([0.0, -1.0])
    expected = (math.log(2) + softplus(-2.0)) / 2 + (math.log(2) + softplus(-1.0)) / 2
    np.testing.assert_allclose(logistic_loss(real, fake), expected, rtol=1e-6)


def test_r1_penalty_of_linear_discriminator_is_squared_weight_norm():
    w = jnp.array([[1.0, -2.0], [0.5, 0.0], [0.0, 3.0]])  # (P=3, n=2), ||w||^2 = 14.25
    real = jax.random.normal(jax.random.key(0), (4, 3, 2))
    params = {"w": w, "b": jnp.asarray(0.3)}
    np.testing.assert_allclose(r1_penalty(lambda s: LINEAR.apply(params, s), real), 14.25, rtol=1e-6)


def test_r1_penalty_of_quadratic_discriminator():
    """l(s) = sum(s^2): grad = 2 s, so the penalty is mean_b 4 ||s_b||^2."""
    real = jnp.array([[[1.0, 0.0]], [[1.0, 2.0]]])  # (2, 1, 2): ||s||^2 = 1, 5
    np.testing.assert_allclose(r1_penalty(lambda s: jnp.sum(s**2, axis=(-2, -1)), real), 12.0, rtol=1e-6)


def test_discriminator_loss_linear_hand_worked():
    # P = 1, n = 2; w = (1, -1), b = 0: real logits (1, 0), fake logits (-2, 0)
    params = {"w": jnp.array([[1.0, -1.0]]), "b": jnp.asarray(0.0)}
    batch = DiscriminatorBatch(
        real=jnp.array([[[1.0, 0.0]], [[2.0, 2.0]]]),
        fake=jnp.array([[[0.0, 2.0]], [[0.0, 0.0]]]),
    )
    loss, metrics = discriminator_loss(params, batch, LINEAR, gamma_r1=4.0)
    logistic = (softplus(-1.0) + math.log(2)) / 2 + (softplus(-2.0) + math.log(2)) / 2
    np.testing.assert_allclose(metrics["disc_logistic"], logistic, rtol=1e-6)
    np.testing.assert_allclose(metrics["disc_r1"], 2.0, rtol=1e-6)  # ||w||^2
    np.testing.assert_allclose(loss, logistic + 0.5 * 4.0 * 2.0, rtol=1e-6)
    # logits 1 > 0 right, 0 wrong (real); -2 < 0 right, 0 wrong (fake)
    np.testing.assert_allclose(metrics["disc_accuracy"], 0.5)
    # d loss / d w of the penalty term is gamma * w
    grad_w = jax.grad(lambda p: discriminator_loss(p, batch, LINEAR, 4.0)[0])(params)["w"]
    grad_logistic = jax.grad(lambda p: discriminator_loss(p, batch, LINEAR, 0.0)[0])(params)["w"]
    np.testing.assert_allclose(grad_w - grad_logistic, 4.0 * params["w"], rtol=1e-6)


def test_generator_loss_hand_values_both_variants():
    params = {"w": jnp.array([[1.0]]), "b": jnp.asarray(0.0)}
    fake = jnp.array([[[0.0]], [[1.0]]])  # logits 0, 1
    sat, m = generator_loss(params, fake, LINEAR)
    np.testing.assert_allclose(sat, -(math.log(2) + softplus(1.0)) / 2, rtol=1e-6)  # E log(1 - Q)
    np.testing.assert_allclose(m["gen_fake_prob"], (0.5 + 1 / (1 + math.exp(-1))) / 2, rtol=1e-6)
    ns, _ = generator_loss(params, fake, LINEAR, non_saturating=True)
    np.testing.assert_allclose(ns, (math.log(2) + softplus(-1.0)) / 2, rtol=1e-6)  # -E log Q
    # both push the fake logits up: the gradient wrt the states is negative
    g = jax.grad(lambda f: generator_loss(params, f, LINEAR)[0])(fake)
    assert bool(jnp.all(g < 0))


def test_discriminator_loss_decreases_with_adam_on_fixed_data():
    n, P = 3, 5
    model = make_discriminator(DiscriminatorConfig(n, lstm_size=8))
    params = model.init(jax.random.key(1))
    key_real, key_fake = jax.random.split(jax.random.key(2))
    batch = DiscriminatorBatch(
        real=1.0 + 0.3 * jax.random.normal(key_real, (16, P, n)),
        fake=-1.0 + 0.3 * jax.random.normal(key_fake, (16, P, n)),
    )
    opt = make_optimizer(1e-2, 1.0)

    @jax.jit
    def step(params, opt_state):
        (_, metrics), grads = jax.value_and_grad(discriminator_loss, has_aux=True)(params, batch, model, 0.1)
        updates, opt_state = opt.update(grads, opt_state, params)
        return optax.apply_updates(params, updates), opt_state, metrics

    opt_state = opt.init(params)
    history = []
    for _ in range(25):  # a host loop here only to keep the test's compile small
        params, opt_state, metrics = step(params, opt_state)
        history.append(metrics)
    metrics = jax.tree.map(lambda *v: jnp.stack(v), *history)
    first, last = float(metrics["disc_loss"][0]), float(metrics["disc_loss"][-1])
    assert all(np.isfinite(np.asarray(v)).all() for v in metrics.values())
    assert last < 0.7 * first, (first, last)
    assert float(metrics["disc_accuracy"][-1]) == 1.0


# --------------------------------------------------------------------------- supervised


def test_dynamics_loss_hand_worked_and_grad():
    model = make_dynamics(DynamicsConfig(2, 1, hidden=SMALL))
    stats = TransitionStats(
        obs=NormStats(jnp.zeros(2), jnp.ones(2)),
        delta=NormStats(jnp.array([1.0, 0.0]), jnp.array([2.0, 0.5])),
    )
    params = model.init(jax.random.key(3), stats)
    params = params._replace(net=_zero_output_layer(params.net, [0.0, 0.0]))
    batch = Transitions(
        obs=jnp.array([[0.0, 0.0], [1.0, 1.0]]),
        action=jnp.zeros((2, 1)),
        next_obs=jnp.array([[3.0, 0.5], [2.0, 1.0]]),
    )
    # normalised targets: ((3-1)/2, 0.5/0.5) = (1, 1); ((1-1)/2, 0/0.5) = (0, 0)
    loss, metrics = dynamics_loss(params, batch, model)
    np.testing.assert_allclose(loss, (1 + 1 + 0 + 0) / 4, rtol=1e-6)
    # raw prediction obs + (1, 0): errors (2, 0.5) and (0, 0)
    np.testing.assert_allclose(metrics["dynamics_raw_mse"], (4 + 0.25) / 4, rtol=1e-6)
    # with weights (0, 1) only the perfectly predicted second sample counts
    np.testing.assert_allclose(dynamics_loss(params, batch, model, jnp.array([0.0, 1.0]))[0], 0.0, atol=1e-7)
    grads = jax.grad(lambda p: dynamics_loss(p, batch, model)[0])(params)
    assert all(float(jnp.abs(g).max()) == 0.0 for g in jax.tree.leaves(grads.stats))


def test_bc_loss_hand_worked():
    model = make_policy(PolicyConfig(2, 2, hidden=SMALL))
    params = model.init(jax.random.key(4))
    params = params._replace(net=_zero_output_layer(params.net, [0.0, math.atanh(0.5)]))  # pi(s) = (0, 0.5)
    batch = StateActions(obs=jnp.ones((3, 2)), action=jnp.array([[1.0, 0.5], [0.0, 0.5], [-1.0, -0.5]]))
    loss, metrics = bc_loss(params, batch, model)
    np.testing.assert_allclose(loss, (1 + 0 + 0 + 0 + 1 + 1) / 6, rtol=1e-6)
    assert set(metrics) == {"bc_loss"}


def test_next_state_loss_hand_worked():
    model = make_next_state(NextStateConfig(2, hidden=SMALL))
    stats = TransitionStats(obs=NormStats(jnp.zeros(2), jnp.ones(2)), delta=NormStats(jnp.zeros(2), jnp.full(2, 0.5)))
    params = model.init(jax.random.key(5), stats)
    params = params._replace(net=_zero_output_layer(params.net, [1.0, 0.0]))  # predicts x + (0.5, 0)
    batch = StatePairs(obs=jnp.zeros((1, 2)), next_obs=jnp.array([[0.5, 1.0]]))
    loss, metrics = next_state_loss(params, batch, model)
    np.testing.assert_allclose(loss, (0 + 4) / 2, rtol=1e-6)  # normalised targets (1, 2), pred (1, 0)
    np.testing.assert_allclose(metrics["next_state_raw_mse"], (0 + 1) / 2, rtol=1e-6)


# --------------------------------------------------------------------------- L2 baselines


def test_l2_losses_hand_worked():
    states = jnp.zeros((1, 2, 2))
    demo_states = jnp.array([[[1.0, 2.0], [0.0, 4.0]]])
    stats = NormStats(jnp.zeros(2), jnp.array([1.0, 2.0]))
    loss_s, _ = l2_mpc_s_loss(states, demo_states, stats=stats)
    np.testing.assert_allclose(loss_s, ((1 + 1) + (0 + 4)) / 2, rtol=1e-6)
    loss_masked, _ = l2_mpc_s_loss(states, demo_states, mask=jnp.array([1.0, 0.0]))
    np.testing.assert_allclose(loss_masked, 0.5, rtol=1e-6)
    gen = Trajectories(states=states, actions=jnp.zeros((1, 1, 1)))
    demo = Trajectories(states=demo_states, actions=jnp.array([[[0.5]]]))
    loss_sa, m = l2_mpc_sa_loss(gen, demo, stats=stats, action_weight=2.0)
    np.testing.assert_allclose(m["l2_action"], 0.25, rtol=1e-6)
    np.testing.assert_allclose(loss_sa, 3.0 + 2.0 * 0.25, rtol=1e-6)
    with pytest.raises(ValueError, match="same shape"):
        l2_mpc_s_loss(states, demo_states[:, :1])


# --------------------------------------------------------------------------- optimisation


def test_polyak_hand_worked():
    old = {"a": jnp.asarray(1.0), "b": [jnp.array([2.0, 4.0])]}
    new = {"a": jnp.asarray(3.0), "b": [jnp.array([12.0, 4.0])]}
    mixed = polyak(old, new, 0.9)  # 0.9 * old + 0.1 * new
    np.testing.assert_allclose(mixed["a"], 1.2, rtol=1e-6)
    np.testing.assert_allclose(mixed["b"][0], [3.0, 4.0], rtol=1e-6)
    np.testing.assert_allclose(polyak(old, new, 0.0)["a"], 3.0)
    np.testing.assert_allclose(polyak(old, new, 1.0)["a"], 1.0)
    traced = jax.jit(polyak)(old, new, jnp.asarray(0.5))
    np.testing.assert_allclose(traced["a"], 2.0)


def test_optimizer_matches_optax_chain_and_clips():
    params = {"w": jnp.array([1.0, -1.0])}
    grads_seq = [{"w": jnp.array([30.0, 40.0])}, {"w": jnp.array([0.3, -0.4])}]  # norms 50 and 0.5
    ours, ref = make_optimizer(1e-3, 1.0), optax.chain(optax.clip_by_global_norm(1.0), optax.adam(1e-3))
    s_ours, s_ref = ours.init(params), ref.init(params)
    for g in grads_seq:
        u_ours, s_ours = ours.update(g, s_ours, params)
        u_ref, s_ref = ref.update(g, s_ref, params)
        np.testing.assert_allclose(u_ours["w"], u_ref["w"], rtol=1e-6)
    unclipped = optax.adam(1e-3)
    s_un = unclipped.init(params)
    for g in grads_seq:
        u_un, s_un = unclipped.update(g, s_un, params)
    assert not np.allclose(u_un["w"], u_ours["w"], rtol=1e-3)  # clipping changed the second step


def test_optimizer_learning_rate_is_traced_and_vmappable():
    params = {"w": jnp.array([1.0, -1.0])}
    grads = {"w": jnp.array([0.5, -2.0])}

    def first_update(lr):
        opt = make_optimizer(lr, 1.0)
        updates, state = opt.update(grads, opt.init(params), params)
        return updates["w"], state.hyperparams["learning_rate"]

    lrs = jnp.array([1e-3, 1e-2])
    updates, lr_seen = jax.jit(jax.vmap(first_update))(lrs)
    # Adam's first step is -lr * g / (|g| + eps) ~ -lr * sign(g)
    np.testing.assert_allclose(updates, -lrs[:, None] * jnp.sign(grads["w"]), rtol=1e-4)
    np.testing.assert_allclose(lr_seen, lrs)

    traces = []

    @jax.jit
    def step(state):
        traces.append(1)  # runs once per trace
        return make_optimizer(1e-3).update(grads, state, params)

    u_a, _ = step(make_optimizer(1e-3).init(params))
    u_b, _ = step(make_optimizer(5e-4).init(params))  # another learning rate: no new trace
    assert len(traces) == 1
    np.testing.assert_allclose(u_b["w"], 0.5 * u_a["w"], rtol=1e-5)  # the rate is read from the state


def test_public_api_is_listed():
    for name in losses.__all__:
        assert hasattr(losses, name)


def test_r1_is_taken_in_the_discriminators_normalised_coordinates():
    """With stats std = 4, a discriminator linear in z = (x - mean) / std has R1 = ||w||^2 in z
    (not ||w||^2 / 16 in raw units): the penalty does not depend on the data's units."""
    from typing import NamedTuple

    from ganmpc_jax.normalize import NormStats

    class P(NamedTuple):
        w: jax.Array
        stats: NormStats

    class M(NamedTuple):
        apply: object

    w = jnp.array([[1.0, -2.0], [0.5, 3.0]])  # (P, n)
    params = P(w, NormStats(jnp.array([1.0, -1.0]), jnp.array([4.0, 4.0])))
    model = M(lambda p, s: jnp.sum(((s - p.stats.mean) / p.stats.std) * p.w, axis=(-2, -1)))
    real = jnp.ones((3, 2, 2))
    _, metrics = discriminator_loss(params, DiscriminatorBatch(real, real), model, gamma_r1=1.0)
    np.testing.assert_allclose(metrics["disc_r1"], float(jnp.sum(w**2)), rtol=1e-6)
