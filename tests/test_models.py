"""Tests of ganmpc_jax.normalize and ganmpc_jax.models: shapes, hand-worked values,
jit/vmap parity, derivatives that iLQR needs, and the state mask."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ganmpc_jax import models
from ganmpc_jax.losses import Transitions, dynamics_loss
from ganmpc_jax.models import (
    CostConfig,
    DiscriminatorConfig,
    DynamicsConfig,
    NextStateConfig,
    PolicyConfig,
    bind_cost_params,
    make_cost,
    make_discriminator,
    make_dynamics,
    make_next_state,
    make_policy,
    without_learned_term,
)
from ganmpc_jax.normalize import (
    NormStats,
    TransitionStats,
    denormalize,
    fit_stats,
    fit_transition_stats,
    identity_stats,
    normalize,
)

N, M, T = 3, 2, 4
SMALL = (16, 16)


@functools.lru_cache(maxsize=None)
def _init(maker, config, seed=0):
    """``(model, params)`` for a config, initialised once per test session (inits cost compiles)."""
    model = maker(config)
    return model, model.init(jax.random.key(seed))


def _zero_output_layer(variables, bias=None):
    """Copy of MLP variables whose output layer is zero (or a given bias)."""
    inner = dict(variables["params"])
    out = {"kernel": jnp.zeros_like(inner["out"]["kernel"]), "bias": jnp.zeros_like(inner["out"]["bias"])}
    if bias is not None:
        out["bias"] = jnp.asarray(bias, out["bias"].dtype)
    inner["out"] = out
    return {"params": inner}


# --------------------------------------------------------------------------- normaliser


def test_fit_stats_values_floor_and_roundtrip():
    data = jnp.array([[1.0, 5.0, 2.0], [3.0, 5.0, 4.0]])
    stats = fit_stats(data, std_floor=0.1)
    np.testing.assert_allclose(stats.mean, [2.0, 5.0, 3.0])
    np.testing.assert_allclose(stats.std, [1.0, 0.1, 1.0])  # the constant column is floored
    x = jnp.array([0.5, -1.0, 7.0])
    np.testing.assert_allclose(denormalize(stats, normalize(stats, x)), x, rtol=1e-6)
    np.testing.assert_allclose(normalize(stats, x), [-1.5, -60.0, 4.0], rtol=1e-6)


def test_fit_stats_weights_ignore_padding_and_reduce_leading_axes():
    data = jnp.array([[[1.0], [3.0]], [[100.0], [-50.0]]])  # (2, 2, 1)
    weights = jnp.array([[1.0, 1.0], [0.0, 0.0]])
    stats = fit_stats(data, weights=weights)
    np.testing.assert_allclose(stats.mean, [2.0])
    np.testing.assert_allclose(stats.std, [1.0])
    with pytest.raises(ValueError, match="weights"):
        fit_stats(data, weights=jnp.ones((4,)))


def test_fit_transition_stats():
    obs = jnp.array([[0.0, 1.0], [2.0, 1.0]])
    nxt = obs + jnp.array([[1.0, 0.0], [3.0, 0.0]])
    stats = fit_transition_stats(obs, nxt, std_floor=1e-3)
    np.testing.assert_allclose(stats.delta.mean, [2.0, 0.0])
    np.testing.assert_allclose(stats.delta.std, [1.0, 1e-3], rtol=1e-6)


# --------------------------------------------------------------------------- dynamics


def test_dynamics_shapes_default_config():
    model = make_dynamics(DynamicsConfig(obs_dim=N, action_dim=M))
    params = jax.eval_shape(model.init, jax.random.key(0))
    kernels = [params.net["params"][f"hidden_{i}"]["kernel"].shape for i in range(4)]
    assert kernels == [(N + M, 200), (200, 200), (200, 200), (200, 200)]
    assert params.net["params"]["out"]["kernel"].shape == (200, N)
    x, u = jax.ShapeDtypeStruct((N,), jnp.float32), jax.ShapeDtypeStruct((M,), jnp.float32)
    assert jax.eval_shape(model.apply, params, x, u).shape == (N,)
    xb, ub = jax.ShapeDtypeStruct((5, N), jnp.float32), jax.ShapeDtypeStruct((5, M), jnp.float32)
    assert jax.eval_shape(model.apply, params, xb, ub).shape == (5, N)
    assert jax.eval_shape(model.dynamics, x, u, 0, params).shape == (N,)


def test_dynamics_zero_network_is_mean_delta():
    """next = obs + mean_dx + std_dx * net(...): with net == 0, next = obs + mean_dx."""
    model, params = _init(make_dynamics, DynamicsConfig(N, M, hidden=SMALL))
    stats = TransitionStats(
        obs=NormStats(jnp.array([1.0, 2.0, 3.0]), jnp.array([2.0, 2.0, 2.0])),
        delta=NormStats(jnp.array([0.1, -0.2, 0.3]), jnp.array([0.5, 0.5, 0.5])),
    )
    params = params._replace(stats=stats, net=_zero_output_layer(params.net, bias=[1.0, 0.0, -2.0]))
    x = jnp.array([0.0, 1.0, -1.0])
    # net output is the bias (1, 0, -2): delta = mean + std * bias
    np.testing.assert_allclose(model.apply(params, x, jnp.zeros(M)), x + jnp.array([0.6, -0.2, -0.7]), rtol=1e-6)


def test_dynamics_jit_vmap_equals_loop_and_stats_get_no_gradient():
    model, params = _init(make_dynamics, DynamicsConfig(N, M, hidden=SMALL))
    xs = jax.random.normal(jax.random.key(2), (4, N))
    us = jax.random.normal(jax.random.key(3), (4, M))
    batched = jax.jit(jax.vmap(model.apply, in_axes=(None, 0, 0)))(params, xs, us)
    looped = jnp.stack([model.apply(params, xs[i], us[i]) for i in range(4)])
    np.testing.assert_allclose(batched, looped, rtol=1e-5, atol=1e-6)
    grads = jax.grad(lambda p: jnp.sum(model.apply(p, xs, us) ** 2))(params)
    for leaf in jax.tree.leaves(grads.stats):
        np.testing.assert_array_equal(leaf, 0.0)
    assert any(float(jnp.abs(g).sum()) > 0 for g in jax.tree.leaves(grads.net))


@pytest.mark.parametrize("activation", ["relu", "swish"])
def test_dynamics_derivatives_for_ilqr(activation):
    model, params = _init(make_dynamics, DynamicsConfig(N, M, hidden=SMALL, activation=activation))
    x, u = jnp.array([0.3, -0.2, 0.1]), jnp.array([0.5, -0.5])
    derivatives = jax.jit(
        lambda x, u: (
            jax.jacobian(model.dynamics, argnums=(0, 1))(x, u, 0, params),
            jax.hessian(model.dynamics, argnums=(0, 1))(x, u, 0, params),
        )
    )
    (fx, fu), hess = derivatives(x, u)
    assert fx.shape == (N, N) and fu.shape == (N, M)
    assert hess[0][0].shape == (N, N, N) and hess[1][1].shape == (N, M, M)
    assert all(bool(jnp.all(jnp.isfinite(h))) for h in jax.tree.leaves(hess))
    if activation == "swish":  # smooth: curvature really comes through
        assert float(jnp.abs(hess[0][0]).max()) > 0


def test_dynamics_jacobian_matches_finite_differences():
    model, params = _init(make_dynamics, DynamicsConfig(N, M, hidden=SMALL, activation="tanh"))
    with jax.enable_x64(True):
        params = jax.tree.map(lambda a: jnp.asarray(a, jnp.float64), params)
        x, u = jnp.array([0.3, -0.2, 0.1]), jnp.array([0.5, -0.5])

        @jax.jit
        def jacobian_and_fd(x, u, params):
            eps = 1e-6
            step = jax.vmap(model.dynamics, in_axes=(0, None, None, None))
            fd = (step(x + eps * jnp.eye(N), u, 0, params) - step(x - eps * jnp.eye(N), u, 0, params)).T / (2 * eps)
            return jax.jacobian(model.dynamics)(x, u, 0, params), fd

        fx, fd = jacobian_and_fd(x, u, params)
        np.testing.assert_allclose(fx, fd, rtol=1e-6, atol=1e-8)


def test_dynamics_ensemble_is_the_mean_of_its_members_each_fitted_by_its_own_loss():
    """E = 3: member e is the single network initialised from split(key, 3)[e]; the model predicts
    their mean normalised delta; the loss is the members' mean loss, so each member's gradient is
    its own loss's over E."""
    single, _ = _init(make_dynamics, DynamicsConfig(N, M, hidden=SMALL))
    model = make_dynamics(DynamicsConfig(N, M, hidden=SMALL, ensemble=3))
    key = jax.random.key(4)
    params = model.init(key)
    members = [single.init(k) for k in jax.random.split(key, 3)]
    assert params.net["params"]["out"]["kernel"].shape == (3,) + members[0].net["params"]["out"]["kernel"].shape
    xs = jax.random.normal(jax.random.key(5), (6, N))
    us = jax.random.normal(jax.random.key(6), (6, M))
    each = jnp.stack([single.normalized_delta(p, xs, us) for p in members])
    np.testing.assert_allclose(model.member_deltas(params, xs, us), each, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(model.normalized_delta(params, xs, us), each.mean(0), rtol=1e-5, atol=1e-6)
    assert model.dynamics(xs[0], us[0], 0, params).shape == (N,)
    batch = Transitions(xs, us, xs + 0.1 * jnp.sin(xs))
    loss, _ = dynamics_loss(params, batch, model)
    solo = [dynamics_loss(p, batch, single)[0] for p in members]
    np.testing.assert_allclose(loss, np.mean(solo), rtol=1e-5)
    grads = jax.grad(lambda p: dynamics_loss(p, batch, model)[0])(params)
    solo_grad = jax.grad(lambda p: dynamics_loss(p, batch, single)[0])(members[1])
    np.testing.assert_allclose(grads.net["params"]["out"]["kernel"][1], solo_grad.net["params"]["out"]["kernel"] / 3,
                               rtol=1e-4, atol=1e-7)
    with pytest.raises(ValueError, match="ensemble"):
        DynamicsConfig(N, M, ensemble=0)


def test_bad_config_gives_one_clear_error():
    with pytest.raises(ValueError, match="activation"):
        DynamicsConfig(N, M, activation="gelu")
    with pytest.raises(ValueError, match="obs_dim"):
        PolicyConfig(0, M)
    with pytest.raises(ValueError, match="alpha_init"):
        CostConfig(N, M, T, alpha_init=1.0)
    with pytest.raises(ValueError, match="mask"):
        make_discriminator(DiscriminatorConfig(N)).init(jax.random.key(0), mask=jnp.ones(N + 1))
    with pytest.raises(ValueError, match="target"):
        bind_cost_params(None, jnp.ones(N + 1), identity_stats(N))


# --------------------------------------------------------------------------- policy, N_Psi


def test_policy_shapes_bounds_jit_vmap():
    model, params = _init(make_policy, PolicyConfig(N, M, hidden=SMALL))
    obs = 100.0 * jax.random.normal(jax.random.key(7), (6, N))
    act = jax.jit(model.apply)(params, obs)
    assert act.shape == (6, M)
    assert bool(jnp.all(jnp.abs(act) <= 1.0))
    vm = jax.vmap(model.apply, in_axes=(None, 0))(params, obs)
    np.testing.assert_allclose(vm, act, rtol=1e-5, atol=1e-6)
    assert model.apply(params, obs[0]).shape == (M,)


def test_next_state_shapes_and_horizon_is_iterated_apply():
    model, params = _init(make_next_state, NextStateConfig(N, hidden=SMALL))
    x = jnp.array([0.1, 0.2, 0.3])
    assert model.apply(params, x).shape == (N,)
    horizon = model.predict_horizon(params, x, 3)
    assert horizon.shape == (3, N)
    x1 = model.apply(params, x)
    np.testing.assert_allclose(horizon[0], x1, rtol=1e-6)
    np.testing.assert_allclose(horizon[2], model.apply(params, model.apply(params, x1)), rtol=1e-5)
    assert model.predict_horizon(params, jnp.ones((5, N)), 3).shape == (5, 3, N)


# --------------------------------------------------------------------------- cost


def test_small_output_init_starts_the_learned_term_near_zero_with_live_gradients():
    """cost_init_scale: the learned term starts at scale^2 of the Glorot start; gradients stay nonzero."""
    stats = NormStats(jnp.zeros(N), jnp.ones(N))
    x, u, target = jnp.array([0.3, -0.2, 0.5]), jnp.zeros(M), jnp.array([1.0, 0.0, -1.0])
    key = jax.random.key(3)
    learned_terms = {}
    for scale in (1.0, 0.01):
        model = make_cost(CostConfig(N, M, T, hidden=SMALL, out_init_scale=scale))
        learned = model.init(key)
        params = bind_cost_params(learned, target, stats)
        learned_terms[scale] = float(model.terms(x, u, jnp.int32(T), params).learned)
        grads = jax.grad(lambda lp: model.cost(x, u, jnp.int32(T), params._replace(learned=lp)))(learned)
        assert max(float(jnp.abs(g).max()) for g in jax.tree.leaves(grads.net)) > 0.0
    # Same hidden layers (same key), output kernel scaled by 0.01: the squared norm scales by 1e-4.
    np.testing.assert_allclose(learned_terms[0.01], 1e-4 * learned_terms[1.0], rtol=1e-3)
    with pytest.raises(ValueError, match="out_init_scale"):
        CostConfig(N, M, T, out_init_scale=0.0)


def _cost_setup(target=None, mask=None, hidden=SMALL, activation="relu"):
    model, learned = _init(make_cost, CostConfig(N, M, T, hidden=hidden, activation=activation))
    stats = NormStats(jnp.array([0.0, 1.0, -1.0]), jnp.array([1.0, 2.0, 0.5]))
    target = jnp.array([1.0, 1.0, 0.0]) if target is None else target
    params = bind_cost_params(learned, target, stats, mask=mask, gamma=2.0, state_weight=0.5, action_weight=0.1)
    return model, params


def test_cost_terms_hand_worked():
    model, params = _cost_setup()
    learned = params.learned._replace(net=_zero_output_layer(params.learned.net, bias=[1.0, -2.0, 0.0]))
    params = params._replace(learned=learned)
    x, u = jnp.array([0.0, 3.0, -0.5]), jnp.array([1.0, -2.0])
    # z(x) - z(target) = (x - target) / std = (-1, 1, -1)  -> distance 3
    terms = model.terms(x, u, 1, params)
    np.testing.assert_allclose(terms.distance, 3.0, rtol=1e-6)
    np.testing.assert_allclose(terms.action, 5.0, rtol=1e-6)
    np.testing.assert_allclose(terms.learned, 5.0, rtol=1e-6)  # ||(1, -2, 0)||^2
    np.testing.assert_allclose(terms.alpha, 0.5, rtol=1e-6)
    # stage: (1 - a) * w_s * d + w_a * |u|^2 = 0.5 * 0.5 * 3 + 0.1 * 5
    np.testing.assert_allclose(model.cost(x, u, 1, params), 0.75 + 0.5, rtol=1e-6)
    # terminal: gamma * ((1 - a) d + a learned) = 2 * (1.5 + 2.5)
    np.testing.assert_allclose(model.cost(x, jnp.zeros(M), T, params), 8.0, rtol=1e-6)


def test_without_learned_term_removes_only_the_learned_term():
    model, params = _cost_setup()
    learned = params.learned._replace(net=_zero_output_layer(params.learned.net, bias=[1.0, -2.0, 0.0]))
    params = params._replace(learned=learned)
    ablated = params._replace(learned=without_learned_term(params.learned))
    x, u = jnp.array([0.0, 3.0, -0.5]), jnp.array([1.0, -2.0])
    full, cut = model.terms(x, u, T, params), model.terms(x, u, T, ablated)
    assert float(full.learned) == pytest.approx(5.0) and float(cut.learned) == 0.0
    for name in ("distance", "action", "alpha"):
        assert float(getattr(cut, name)) == pytest.approx(float(getattr(full, name)))
    # terminal without the learned term: gamma * (1 - a) * d = 2 * 0.5 * 3; stages unchanged
    np.testing.assert_allclose(cut.total, 3.0, rtol=1e-6)
    np.testing.assert_allclose(model.cost(x, u, 1, ablated), model.cost(x, u, 1, params), rtol=1e-6)


def test_cost_per_step_target_is_indexed_by_t():
    targets = jnp.arange((T + 1) * N, dtype=jnp.float32).reshape(T + 1, N)
    model, params = _cost_setup(target=targets)
    x = jnp.zeros(N)
    for t in (0, 2, T):
        _, single = _cost_setup(target=targets[t])
        np.testing.assert_allclose(
            model.terms(x, jnp.zeros(M), t, params).distance,
            model.terms(x, jnp.zeros(M), t, single).distance,
            rtol=1e-6,
        )
    with pytest.raises(ValueError, match="T\\+1"):
        model.cost(x, jnp.zeros(M), 0, params._replace(target=targets[:T]))


@pytest.mark.parametrize("activation", ["relu", "swish"])
def test_cost_is_scalar_with_finite_hessian(activation):
    model, params = _cost_setup(activation=activation)
    x, u = jnp.array([0.2, 0.4, -0.3]), jnp.array([0.1, 0.2])
    cost_and_hessian = jax.jit(
        lambda t: (model.cost(x, u, t, params), jax.hessian(model.cost, argnums=(0, 1))(x, u, t, params))
    )
    for t in (0, T):
        c, hess = cost_and_hessian(jnp.asarray(t))
        assert c.shape == ()
        assert hess[0][0].shape == (N, N) and hess[1][1].shape == (M, M)
        assert all(bool(jnp.all(jnp.isfinite(h))) for h in jax.tree.leaves(hess))
    # the action penalty makes the stage control Hessian 2 * w_a * I
    huu = jax.hessian(model.cost, argnums=1)(x, u, 0, params)
    np.testing.assert_allclose(huu, 0.2 * jnp.eye(M), rtol=1e-5)


def test_cost_vmaps_over_per_problem_targets_and_time():
    model, params = _cost_setup()
    targets = jax.random.normal(jax.random.key(10), (5, N))
    in_axes = params._replace(
        learned=None, target=0, stats=None, mask=None, gamma=None, state_weight=None, action_weight=None,
        action_ref=None,
    )
    x = jnp.zeros(N)
    batched = jax.vmap(model.cost, in_axes=(None, None, None, in_axes))(x, jnp.zeros(M), T, params._replace(target=targets))
    looped = jnp.stack([model.cost(x, jnp.zeros(M), T, params._replace(target=tg)) for tg in targets])
    np.testing.assert_allclose(batched, looped, rtol=1e-5)
    ts = jnp.arange(T + 1)
    per_t = jax.jit(jax.vmap(model.cost, in_axes=(None, None, 0, None)))(x, jnp.zeros(M), ts, params)
    assert per_t.shape == (T + 1,)


def test_cost_gradient_reaches_learned_params_only_through_learned():
    model, params = _cost_setup()
    grads = jax.grad(model.cost, argnums=3)(jnp.array([0.2, 0.4, -0.3]), jnp.zeros(M), T, params)
    assert float(jnp.abs(grads.learned.alpha_logit)) > 0
    assert any(float(jnp.abs(g).sum()) > 0 for g in jax.tree.leaves(grads.learned.net))
    for leaf in jax.tree.leaves(grads.stats):
        np.testing.assert_array_equal(leaf, 0.0)


def test_cost_mask_removes_masked_target_entries():
    mask = jnp.array([1.0, 0.0, 1.0])
    model, params = _cost_setup(mask=mask)
    x = jnp.array([0.2, 0.4, -0.3])
    g_target = jax.grad(lambda g: model.cost(x, jnp.zeros(M), T, params._replace(target=g)))(params.target)
    assert float(g_target[1]) == 0.0 and float(jnp.abs(g_target[jnp.array([0, 2])]).min()) > 0
    # the masked variable of the state does not enter the distance either
    d0 = model.terms(x, jnp.zeros(M), 0, params).distance
    d1 = model.terms(x.at[1].set(50.0), jnp.zeros(M), 0, params).distance
    np.testing.assert_allclose(d0, d1, rtol=1e-6)


# --------------------------------------------------------------------------- discriminator


def test_discriminator_shapes():
    model, params = _init(make_discriminator, DiscriminatorConfig(N, lstm_size=8))
    states = jax.random.normal(jax.random.key(12), (7, 5, N))
    apply = jax.jit(model.apply)
    logits = apply(params, states)
    assert logits.shape == (7,)
    single = apply(params, states[0])
    assert single.shape == ()
    np.testing.assert_allclose(single, logits[0], rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="states"):
        model.apply(params, jnp.ones((7, 5, N + 1)))


def test_discriminator_mask_removes_influence():
    mask = jnp.array([1.0, 0.0, 1.0])
    model, params = _init(make_discriminator, DiscriminatorConfig(N, lstm_size=8))
    params = params._replace(stats=fit_stats(jnp.ones((2, N)) * jnp.array([[1.0], [3.0]])), mask=mask)
    states = jax.random.normal(jax.random.key(14), (4, 5, N))
    changed = states.at[..., 1].set(1e3)
    logits_and_grads = jax.jit(jax.value_and_grad(lambda s: jnp.sum(model.apply(params, s))))
    total, grads = logits_and_grads(states)
    total_changed, _ = logits_and_grads(changed)
    np.testing.assert_array_equal(grads[..., 1], 0.0)
    assert float(jnp.abs(grads[..., 0]).min()) > 0 and float(jnp.abs(grads[..., 2]).min()) > 0
    np.testing.assert_array_equal(total_changed, total)


def test_public_api_is_listed():
    for name in models.__all__:
        assert hasattr(models, name)
    assert identity_stats(2).std.shape == (2,)


def test_action_penalty_measures_departure_from_its_reference():
    """action_ref: the stage's action term is action_weight * |u - r_t|^2 (per-step reference)."""
    model, params = _cost_setup()
    ref = jnp.arange(T * M, dtype=jnp.float32).reshape(T, M) / 10.0
    with_ref = params._replace(action_ref=ref)
    x, u = jnp.array([0.2, -0.1, 0.4]), jnp.full((M,), 0.5)
    for t in range(T):
        plain = model.terms(x, u, jnp.int32(t), params)
        anchored = model.terms(x, u, jnp.int32(t), with_ref)
        np.testing.assert_allclose(anchored.action, float(jnp.sum((u - ref[t]) ** 2)), rtol=1e-6)
        np.testing.assert_allclose(anchored.total - plain.total,
                                   0.1 * (float(jnp.sum((u - ref[t]) ** 2)) - float(jnp.sum(u**2))), rtol=1e-5, atol=1e-7)
    with pytest.raises(ValueError, match="action_ref"):
        model.terms(x, u, jnp.int32(0), params._replace(action_ref=jnp.zeros((T + 1, M))))


def test_occupancy_value_targets_match_a_direct_computation():
    """Kernel density of the demonstrations' states (every state a reference), max-scaled, then the
    discounted occupancy-to-go along each demonstration with its tail taken as staying put."""
    from ganmpc_jax.models.value import ValueConfig, make_value

    rng = np.random.default_rng(0)
    obs = rng.normal(size=(3, 7, 2)).astype(np.float32)
    stats = fit_stats(jnp.asarray(obs.reshape(-1, 2)))
    cfg = ValueConfig(2, hidden=(8,), discount=0.9, bandwidth=0.7, refs=10_000)  # refs >= states: all of them
    got = np.asarray(make_value(cfg).targets(jax.random.PRNGKey(0), jnp.asarray(obs), stats))
    z = (obs.reshape(-1, 2) - np.asarray(stats.mean)) / np.asarray(stats.std)
    rho = np.exp(-((z[:, None] - z[None]) ** 2).sum(-1) / (2 * 0.7**2)).mean(1)
    rho = (rho / rho.max()).reshape(3, 7)
    want = np.zeros_like(rho)
    acc = rho[:, -1] / (1 - 0.9)
    want[:, -1] = acc
    for t in range(5, -1, -1):
        acc = rho[:, t] + 0.9 * acc
        want[:, t] = acc
    np.testing.assert_allclose(got, (1 - 0.9) * want, rtol=1e-4, atol=1e-5)
    assert got.max() <= 1.0 + 1e-5 and got.min() > 0


@pytest.mark.parametrize("bad", [dict(discount=1.0), dict(discount=0.0), dict(bandwidth=0.0), dict(refs=0)])
def test_occupancy_value_config_checks(bad):
    from ganmpc_jax.models.value import ValueConfig

    with pytest.raises(ValueError, match=next(iter(bad))):
        ValueConfig(3, **bad)
