"""iLQR: exact on LQ problems, KKT-exact with bounds, exact implicit gradients, batched, robust.

All tests run in float64 (`jax.enable_x64`), on small shapes, on CPU.
"""

from __future__ import annotations


import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.optimize

from ganmpc_jax import mpc


@pytest.fixture(autouse=True)
def _x64():
    with jax.enable_x64(True):
        yield


# ------------------------------------------------------------------------------------------------
# A random time-varying LQ problem and its dense (independent) solution.

N, M, T = 4, 2, 6


def _lq_problem(seed: int):
    rng = np.random.default_rng(seed)
    p = dict(
        a=np.eye(N) + 0.2 * rng.standard_normal((T, N, N)),
        b=0.5 * rng.standard_normal((T, N, M)),
        c=0.1 * rng.standard_normal((T, N)),
    )
    def spd(k, shift):
        l = rng.standard_normal((T + 1, k, k))
        return np.einsum("tij,tkj->tik", l, l) / k + shift * np.eye(k)

    q = spd(N, 0.1)
    r = spd(M, 0.5)[:T]
    s = 0.1 * rng.standard_normal((T, M, N))  # cross term u^T S x
    qv = rng.standard_normal((T + 1, N))
    rv = rng.standard_normal((T, M))
    cost_p = dict(q=q, r=r, s=s, qv=qv, rv=rv)
    x0 = rng.standard_normal(N)
    return x0, cost_p, p


def _lq_dynamics(x, u, t, p):
    return p["a"][t] @ x + p["b"][t] @ u + p["c"][t]


def _lq_cost(x, u, t, p):
    tc = jnp.minimum(t, T - 1)
    stage = 0.5 * u @ p["r"][tc] @ u + u @ p["s"][tc] @ x + p["rv"][tc] @ u
    state = 0.5 * x @ p["q"][t] @ x + p["qv"][t] @ x
    return state + jnp.where(t == T, 0.0, stage)


def _dense_lq_solution(x0, cp, dp):
    """U* = -H^{-1} g for the stacked problem X = Sx x0 + Su U + Sc, by plain numpy."""
    nx, nu = (T + 1) * N, T * M
    sx, su, sc = np.zeros((nx, N)), np.zeros((nx, nu)), np.zeros(nx)
    sx[:N] = np.eye(N)
    for t in range(T):
        rows, nxt = slice(t * N, (t + 1) * N), slice((t + 1) * N, (t + 2) * N)
        sx[nxt] = dp["a"][t] @ sx[rows]
        su[nxt] = dp["a"][t] @ su[rows]
        su[nxt, t * M:(t + 1) * M] += dp["b"][t]
        sc[nxt] = dp["a"][t] @ sc[rows] + dp["c"][t]
    qb = np.zeros((nx, nx)); rb = np.zeros((nu, nu)); mb = np.zeros((nu, nx))
    for t in range(T + 1):
        qb[t * N:(t + 1) * N, t * N:(t + 1) * N] = cp["q"][t]
    for t in range(T):
        rb[t * M:(t + 1) * M, t * M:(t + 1) * M] = cp["r"][t]
        mb[t * M:(t + 1) * M, t * N:(t + 1) * N] = cp["s"][t]
    qv, rv = cp["qv"].reshape(-1), cp["rv"].reshape(-1)
    xf = sx @ x0 + sc
    h = su.T @ qb @ su + rb + mb @ su + su.T @ mb.T
    g = su.T @ (qb @ xf + qv) + mb @ xf + rv
    us = -np.linalg.solve(h, g)
    return us.reshape(T, M), (sx @ x0 + su @ us + sc).reshape(T + 1, N)


def test_lq_is_solved_exactly():
    x0, cp, dp = _lq_problem(0)
    us_ref, xs_ref = _dense_lq_solution(x0, cp, dp)
    res = jax.jit(lambda x0, cp, dp: mpc.ilqr(_lq_cost, _lq_dynamics, x0, jnp.zeros((T, M)), cp, dp, num_iterations=4))(
        x0, cp, dp
    )
    np.testing.assert_allclose(res.us, us_ref, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(res.xs, xs_ref, rtol=1e-9, atol=1e-9)
    assert bool(res.converged)
    assert int(res.iterations) <= 3
    assert float(res.grad_norm) < 1e-8


# ------------------------------------------------------------------------------------------------
# The box QP on its own.


def test_box_qp_matches_lbfgsb_and_kkt():
    rng = np.random.default_rng(1)
    m = 5
    for trial in range(3):
        l = rng.standard_normal((m, m))
        h = l @ l.T + 0.1 * np.eye(m)
        g = 3 * rng.standard_normal(m)
        lo, hi = -np.abs(rng.standard_normal(m)), np.abs(rng.standard_normal(m))
        sol = mpc.box_qp(jnp.asarray(h), jnp.asarray(g), jnp.asarray(lo), jnp.asarray(hi), jnp.zeros(m), num_iterations=m + 1)
        d = np.asarray(sol.d)
        ref = scipy.optimize.minimize(
            lambda z: (0.5 * z @ h @ z + g @ z, h @ z + g),
            np.zeros(m), jac=True, method="L-BFGS-B", bounds=list(zip(lo, hi)),
            options=dict(ftol=1e-15, gtol=1e-12, maxiter=1000),
        )
        q = lambda z: 0.5 * z @ h @ z + g @ z
        assert q(d) <= q(ref.x) + 1e-9
        grad = h @ d + g
        free = np.asarray(sol.free)
        np.testing.assert_allclose(grad[free], 0.0, atol=1e-9)
        assert np.all(grad[~free & (d <= lo)] >= -1e-12) and np.all(grad[~free & (d >= hi)] <= 1e-12)
        assert np.all(d >= lo) and np.all(d <= hi)
        assert (~free).any() or trial > 0  # the first draw has active bounds


# ------------------------------------------------------------------------------------------------
# A nonlinear problem with parameters in the cost and the dynamics.

NN, MM, TT = 3, 2, 5
DT = 0.2


def _nl_dynamics(x, u, t, p):
    # A damped nonlinear system: the tanh gives genuine second-order terms in x and u.
    return x + DT * (jnp.tanh(p["w"] @ x + p["v"] @ u) - p["damp"] * x)


def _nl_cost(x, u, t, p):
    e = x - p["goal"]
    stage = 0.5 * jnp.sum(p["qw"] * e**2) + 0.5 * p["r"] * jnp.sum(u**2) + 0.1 * jnp.sum(jnp.sin(x) * u[0])
    terminal = 2.0 * jnp.sum(p["qw"] * e**2) + 0.05 * jnp.sum(e**4)
    return jnp.where(t == TT, terminal, stage)


def _nl_problem(seed: int = 2):
    rng = np.random.default_rng(seed)
    dp = dict(w=0.8 * rng.standard_normal((NN, NN)), v=rng.standard_normal((NN, MM)), damp=jnp.asarray(0.3))
    cp = dict(goal=jnp.asarray(rng.standard_normal(NN)), qw=jnp.asarray(1.0 + rng.random(NN)), r=jnp.asarray(0.3))
    x0 = jnp.asarray(rng.standard_normal(NN))
    return x0, jax.tree.map(jnp.asarray, cp), jax.tree.map(jnp.asarray, dp)


BOUND = 0.8
ITERS = 30
# Newton iterations (exact Hessians) for a tight solve; the gradient pass is the same either way.
_TIGHT = dict(grad_tol=1e-11, cost_tol=0.0, hessian="exact")
# Every solve of the nonlinear problem below shares these few compiled programs.


def _bounds(bounded: bool):
    lo = jnp.full((TT, MM), -BOUND)
    return (lo, -lo) if bounded else (None, None)


def _solve_nl(x0, cp, dp, us_init, lo, hi, *, gradient: str = "implicit", **kw):
    opts = dict(_TIGHT, **kw)
    return mpc.ilqr(
        _nl_cost, _nl_dynamics, x0, us_init, cp, dp, num_iterations=ITERS, u_min=lo, u_max=hi, gradient=gradient, **opts
    )


_nl_solve = jax.jit(_solve_nl, static_argnames=("gradient", "hessian", "grad_tol", "line_search_mode"))


def _loss(res: mpc.ILQRResult, weights):
    wx, wu = weights
    return jnp.sum(wx * res.xs) + jnp.sum(wu * res.us) + 0.7 * res.cost


def _loss_of(theta, weights, *, gradient: str = "implicit"):
    x0, cp, dp, lo, hi = theta
    return _loss(_solve_nl(x0, cp, dp, jnp.zeros((TT, MM)), lo, hi, gradient=gradient), weights)


_grad_loss = jax.jit(jax.grad(_loss_of), static_argnames=("gradient",))


def _shooting_cost(u_flat, x0, cp, dp):
    us = u_flat.reshape(TT, MM)
    return mpc.trajectory_cost(_nl_cost, mpc.rollout(_nl_dynamics, x0, us, dp), us, cp)


_shooting_value_and_grad = jax.jit(jax.value_and_grad(_shooting_cost))


def test_box_constrained_matches_lbfgsb_and_kkt():
    x0, cp, dp = _nl_problem()
    res = _nl_solve(x0, cp, dp, jnp.zeros((TT, MM)), *_bounds(True))
    assert bool(res.converged)
    assert int(res.active.sum()) >= 2, "the test needs bounds active at the optimum"

    fun = lambda z: tuple(np.asarray(a) for a in _shooting_value_and_grad(jnp.asarray(z), x0, cp, dp))
    ref = scipy.optimize.minimize(
        fun, np.zeros(TT * MM), jac=True, method="L-BFGS-B", bounds=[(-BOUND, BOUND)] * (TT * MM),
        options=dict(ftol=1e-15, gtol=1e-12, maxiter=5000),
    )
    assert float(res.cost) <= ref.fun + 1e-9
    np.testing.assert_allclose(np.asarray(res.us).reshape(-1), ref.x, atol=1e-5)

    # KKT: zero gradient on free controls, the gradient pushes outwards at active bounds.
    _, grad = _shooting_value_and_grad(res.us.reshape(-1), x0, cp, dp)
    grad = np.asarray(grad).reshape(TT, MM)
    us = np.asarray(res.us)
    active = np.asarray(res.active)
    np.testing.assert_allclose(grad[~active], 0.0, atol=1e-9)
    assert np.all(grad[us <= -BOUND] >= 0) and np.all(grad[us >= BOUND] <= 0)
    assert np.all(np.abs(us) <= BOUND)
    assert float(res.grad_norm) < 1e-9

    # Plain iLQR (Gauss-Newton, the default) reaches the same point, more slowly.
    gn = _nl_solve(x0, cp, dp, jnp.zeros((TT, MM)), *_bounds(True), hessian="gauss_newton", grad_tol=1e-6)
    np.testing.assert_allclose(gn.us, res.us, atol=1e-4)
    np.testing.assert_array_equal(gn.active, res.active)


def _central_fd(f, tree, eps=1e-6):
    """Central differences of the scalar f with respect to every float leaf of tree."""
    leaves, treedef = jax.tree.flatten(tree)
    out = []
    for i, leaf in enumerate(leaves):
        flat = np.asarray(leaf, np.float64).reshape(-1)
        g = np.zeros_like(flat)
        for j in range(flat.size):
            def at(delta):
                new = flat.copy(); new[j] += delta
                ls = list(leaves); ls[i] = jnp.asarray(new.reshape(np.shape(leaf)))
                return float(f(jax.tree.unflatten(treedef, ls)))
            g[j] = (at(eps) - at(-eps)) / (2 * eps)
        out.append(g.reshape(np.shape(leaf)))
    return jax.tree.unflatten(treedef, out)


def _assert_tree_close(got, want, rtol):
    for g, w in zip(jax.tree.leaves(got), jax.tree.leaves(want)):
        g, w = np.asarray(g), np.asarray(w)
        scale = max(np.max(np.abs(w)), 1e-3)
        assert np.max(np.abs(g - w)) <= rtol * scale, (g, w)


def _weights():
    rng = np.random.default_rng(5)
    return (jnp.asarray(rng.standard_normal((TT + 1, NN))), jnp.asarray(rng.standard_normal((TT, MM))))


@pytest.mark.parametrize("bounded", [False, pytest.param(True, marks=pytest.mark.slow)],
                         ids=["unbounded", "active-bounds"])
def test_implicit_gradients_match_finite_differences(bounded):
    """d loss / d (x0, cost params, dynamics params[, bounds]) against central differences."""
    x0, cp, dp = _nl_problem()
    lo, hi = _bounds(bounded)
    weights = _weights()
    us0 = jnp.zeros((TT, MM))
    res = _nl_solve(x0, cp, dp, us0, lo, hi)
    assert bool(res.converged) and float(res.grad_norm) < 1e-10
    if bounded:
        assert 2 <= int(res.active.sum()) < TT * MM

    @jax.jit  # one compile, then ~100 cheap calls for the differences
    def f(theta):
        return _loss(_nl_solve(*theta[:3], us0, *theta[3:]), weights)

    theta = (x0, cp, dp, lo, hi)
    grads = _grad_loss(theta, weights)
    _assert_tree_close(grads, _central_fd(f, theta), rtol=1e-5)


@pytest.mark.slow
def test_unrolled_gradient_agrees_with_implicit():
    x0, cp, dp = _nl_problem()
    theta = (x0, cp, dp, *_bounds(True))
    weights = _weights()
    g_imp = _grad_loss(theta, weights)
    g_unr = _grad_loss(theta, weights, gradient="unrolled")
    _assert_tree_close(g_imp, g_unr, rtol=1e-6)


# ------------------------------------------------------------------------------------------------
# Batching, compilation, memory.


def test_vmap_equals_loop_and_nested_vmap():
    x0, cp, dp = _nl_problem()
    rng = np.random.default_rng(2)
    x0s = jnp.asarray(rng.standard_normal((2, 3, NN)))
    goals = jnp.asarray(rng.standard_normal((2, 3, NN)))
    us0 = jnp.zeros((TT, MM))
    lo, hi = _bounds(True)

    def solve(x0_, goal):
        return _nl_solve(x0_, dict(cp, goal=goal), dp, us0, lo, hi)

    batched = jax.jit(jax.vmap(jax.vmap(solve)))(x0s, goals)
    assert batched.us.shape == (2, 3, TT, MM)
    for i in range(2):
        for j in range(3):
            single = solve(x0s[i, j], goals[i, j])
            for got, want in zip(jax.tree.leaves(batched), jax.tree.leaves(single)):
                np.testing.assert_allclose(np.asarray(got)[i, j], np.asarray(want), rtol=1e-10, atol=1e-12)


def test_no_recompilation_on_second_call():
    traces = []

    def solve(x0, cp, dp):
        traces.append(1)
        return mpc.ilqr(_nl_cost, _nl_dynamics, x0, jnp.zeros((TT, MM)), cp, dp, num_iterations=3, u_min=-1.0, u_max=1.0)

    f = jax.jit(solve)
    x0, cp, dp = _nl_problem(0)
    f(x0, cp, dp)
    x1, cp1, dp1 = _nl_problem(1)
    f(x1, cp1, dp1)
    assert len(traces) == 1
    assert f._cache_size() == 1


def _tiny_dynamics(x, u, t, p):
    return jnp.array([x[0] + 0.1 * x[1], x[1] + 0.1 * jnp.sin(p * x[0]) + 0.1 * u[0]])


def _tiny_cost(x, u, t, p):
    return jnp.sum(x**2) + 0.1 * jnp.sum(u**2)


def _grad_temp_bytes(num_iterations: int, gradient: str) -> int:
    def f(p):
        res = mpc.ilqr(
            _tiny_cost, _tiny_dynamics, jnp.ones(2), jnp.zeros((3, 1)), None, p, num_iterations=num_iterations,
            u_min=-1.0, u_max=1.0, gradient=gradient,
        )
        return res.cost + jnp.sum(res.xs)

    compiled = jax.jit(jax.grad(f)).lower(jnp.asarray(1.0)).compile()
    return int(compiled.memory_analysis().temp_size_in_bytes)


@pytest.mark.slow
def test_gradient_memory_does_not_grow_with_iterations():
    implicit = [_grad_temp_bytes(k, "implicit") for k in (2, 50)]
    assert implicit[0] == implicit[1], implicit
    # The measurement can tell: differentiating through the iterations stores every one of them.
    assert _grad_temp_bytes(50, "unrolled") > 10 * implicit[1]


# ------------------------------------------------------------------------------------------------
# Robustness: never NaN, never worse than the guess.


def _nasty_dynamics(x, u, t, p):
    # Exponential growth in u: far from the origin the linearisation is poor, and a full step
    # from a large guess overflows. Indefinite Hessians come from the cost.
    return x + 0.5 * jnp.array([jnp.exp(u[0]) - 1.0, jnp.sinh(3 * u[0]) + x[0] ** 2])


def _nasty_cost(x, u, t, p):
    return jnp.sum(jnp.cos(3 * x)) + 2 * jnp.sum(x**2) * (t == 2) - 0.1 * jnp.sum(u**2) + 0.01 * jnp.sum(u**4)


def test_never_nan_and_never_worse_than_the_guess():
    rng = np.random.default_rng(3)
    x0s = jnp.asarray(3 * rng.standard_normal((6, 2)))
    guesses = jnp.asarray(10 * rng.standard_normal((6, 4, 1)))
    solve = jax.jit(jax.vmap(lambda x0, us: mpc.ilqr(_nasty_cost, _nasty_dynamics, x0, us, None, None, num_iterations=6)))
    res = solve(x0s, guesses)
    finite_init = np.isfinite(np.asarray(res.cost_init))
    assert finite_init.any()
    assert np.all(np.asarray(res.cost)[finite_init] <= np.asarray(res.cost_init)[finite_init])
    assert np.all(np.isfinite(np.asarray(res.us)))
    assert np.all(np.isfinite(np.asarray(res.xs))[finite_init])
    assert np.all(np.isfinite(np.asarray(res.cost))[finite_init])


def test_bad_inputs_get_clear_errors():
    x0, cp, dp = _nl_problem()
    with pytest.raises(ValueError, match="us_init"):
        mpc.ilqr(_nl_cost, _nl_dynamics, x0, jnp.zeros(TT), cp, dp, num_iterations=2)
    with pytest.raises(ValueError, match="num_iterations"):
        mpc.ilqr(_nl_cost, _nl_dynamics, x0, jnp.zeros((TT, MM)), cp, dp, num_iterations=0)
    with pytest.raises(ValueError, match="u_min"):
        mpc.ilqr(_nl_cost, _nl_dynamics, x0, jnp.zeros((TT, MM)), cp, dp, num_iterations=2, u_min=jnp.zeros(3))
    with pytest.raises(ValueError, match="gradient"):
        mpc.ilqr(_nl_cost, _nl_dynamics, x0, jnp.zeros((TT, MM)), cp, dp, num_iterations=2, gradient="exact")


@pytest.mark.slow  # another full compile; CI's 15 minutes keep it out of the fast step
def test_backtracking_line_search_reaches_the_parallel_solution():
    """One step size at a time (CPU) and all at once (GPU) reach the same box-constrained optimum."""
    x0, cp, dp = _nl_problem()
    par = _nl_solve(x0, cp, dp, jnp.zeros((TT, MM)), *_bounds(True), line_search_mode="parallel")
    back = _nl_solve(x0, cp, dp, jnp.zeros((TT, MM)), *_bounds(True), line_search_mode="backtracking")
    assert bool(par.converged) and bool(back.converged)
    np.testing.assert_allclose(back.us, par.us, atol=1e-6)
    assert float(back.cost) == pytest.approx(float(par.cost), rel=1e-9)
    # Its gradients are the implicit ones, whichever search found the solution.
    g = [jax.grad(lambda c, m=m: _nl_solve(x0, c, dp, jnp.zeros((TT, MM)), *_bounds(True),
                                          line_search_mode=m).cost)(cp) for m in ("parallel", "backtracking")]
    for a, b in zip(jax.tree.leaves(g[0]), jax.tree.leaves(g[1])):
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9)
    with pytest.raises(ValueError, match="line_search_mode"):
        _nl_solve(x0, cp, dp, jnp.zeros((TT, MM)), *_bounds(True), line_search_mode="serial")
