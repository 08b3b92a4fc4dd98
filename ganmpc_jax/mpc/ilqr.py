"""A batched, differentiable, control-limited iLQR.

Notation
--------
  T        horizon (number of controls), static
  n, m     state and control dimensions
  x        states,   xs: (T+1, n), xs[0] = x0
  u        controls, us: (T, m)
  t        time index, int32 scalar: 0..T-1 for stages, T for the terminal cost
  cost     cost(x (n,), u (m,), t, cost_params) -> ()   stage cost for t < T; at t = T it is the
           terminal cost, called with u = zeros(m)
  dynamics dynamics(x (n,), u (m,), t, dynamics_params) -> (n,)   x_{t+1} = f(x_t, u_t, t)
  J(us)    sum_t cost(x_t, u_t, t) + cost(x_T, 0, T): the objective of the shooting problem, with
           xs the rollout of us from x0
  lo, hi   control bounds (T, m), lo <= u <= hi; -inf / +inf where unbounded
  mu       Levenberg-Marquardt regularisation added to Q_uu

Algorithm (one iteration; all iterations run in a loop with a fixed budget: `lax.scan`, or a
`lax.while_loop` that ends early once every problem has converged, with the same result)
-----------------------------------------------------------------------------------
  1. The dynamics Jacobians A_t, B_t (forward mode) and the exact gradient and Hessian of the cost
     (forward-over-reverse) at the current trajectory are carried from the previous iteration.
  2. Backward pass: the Riccati recursion of `lqr.backward_pass`; each step solves the box QP
     min_du 1/2 du^T (Q_uu + mu I) du + Q_u^T du over lo - u <= du <= hi - u by projected Newton
     (`boxqp`, Tassa, Mansard and Todorov 2014), giving u_t <- u_t + alpha k_t + K_t (x_new - x_t)
     with K_t zero on clamped rows. If some Q_uu + mu I is not positive definite, mu grows and the
     backward pass is repeated (at most `max_retries` times). The same scan runs the costate
     recursion, giving the exact gradient dJ/du of the current iterate for the convergence test.
  3. Line search: the nonlinear rollouts for all step sizes alpha run at once (vmap); the one of
     lowest cost is taken if it lowers J (with a small Armijo margin), else the iterate is kept and
     mu grows. On success mu shrinks.
  4. The accepted trajectory is linearised for the next iteration.
  A problem whose projected gradient is below `grad_tol`, or whose accepted, nearly undamped step
  lowered J by less than `cost_tol * |J|`, is converged and stops changing, so a vmapped batch gives what separate
  solves give. Only steps that lower J are taken (at the rounding floor of J, a full step that changes
  J by no more than rounding): the result is never worse than the (projected) initial guess and is
  finite whenever that guess's rollout is.

The forward iterations are iLQR (Gauss-Newton in the dynamics: no second derivatives of f), which
is what they need: that model is cheaper and, regularised, gives descent directions. The gradient
pass is different: it must differentiate the *exact* optimality condition.

Gradients (`gradient="implicit"`, the default)
-----------------------------------------------
At a local solution u* with the clamped set C held fixed, the free part of the reduced gradient
vanishes: [dJ/du (u*, theta)]_F = 0, theta = (x0, cost_params, dynamics_params). By the implicit
function theorem, for a cotangent u_bar (which already includes what flows back from xs and the
cost through the rollout),

    w           = H_FF^{-1} u_bar_F   (w_C = 0),   H = d^2 J / du^2  (exact, the reduced Hessian)
    theta_bar  += -d/dtheta [ <dJ/du(u*, theta), w> ]
    bound_bar_C = u_bar_C - (H w)_C   (for controls clamped at that bound)

H w = u_bar is one time-varying LQR solve (`lqr`) whose stage Hessians are the exact Hessians of
the Hamiltonian cost(x, u, t) + lambda_{t+1}^T f(x, u, t) (dynamics second-order terms included),
lambda the costates, with du_C = 0. The mixed term is one reverse-over-forward pass through a single
rollout. Nothing is stored per solver iteration: memory and time of the gradient do not depend on
`num_iterations`. The gradient is exact at a converged local minimum where H_FF is positive
definite; if the factorisation fails there it is retried with a small regularisation, which then
gives the gradient of a slightly damped problem (finite, never NaN). The gradient with respect to
`us_init` is zero (the solution does not depend on the guess). First derivatives only.

`gradient="unrolled"` differentiates through all iterations instead (for testing; memory grows with
`num_iterations`).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax.mpc import boxqp, linalg, lqr

__all__ = ["ILQRResult", "ilqr", "rollout", "trajectory_cost"]

CostFn = Callable[[jax.Array, jax.Array, jax.Array, Any], jax.Array]
DynamicsFn = Callable[[jax.Array, jax.Array, jax.Array, Any], jax.Array]


class ILQRResult(NamedTuple):
    """The result of `ilqr`; a pytree (vmapped solves give a leading batch axis on every field).

    Attributes:
        xs: (T+1, n) states of the returned controls, xs[0] = x0.
        us: (T, m) controls, within the bounds.
        cost: () J(us).
        iterations: () int32, iterations run before convergence (at most num_iterations).
        converged: () bool.
        grad_norm: () max-norm of the projected gradient u - clip(u - dJ/du, lo, hi) at `us`.
        reg: () the final Levenberg-Marquardt regularisation mu.
        active: (T, m) bool, controls at a bound (held fixed by the implicit gradient).
        cost_init: () J of the (projected) initial guess.
    """

    xs: jax.Array
    us: jax.Array
    cost: jax.Array
    iterations: jax.Array
    converged: jax.Array
    grad_norm: jax.Array
    reg: jax.Array
    active: jax.Array
    cost_init: jax.Array


class _Options(NamedTuple):
    """Static solver settings (hashable)."""

    num_iterations: int
    bounded: bool
    grad_tol: float
    cost_tol: float
    reg_init: float
    reg_min: float
    reg_max: float
    reg_factor: float
    max_retries: int
    alphas: tuple[float, ...]
    armijo: float
    box_qp_iterations: int
    unroll: int | bool
    unrolled_gradient: bool
    exact_hessian: bool
    concrete_time: bool
    reverse_jacobian: bool
    early_exit: bool
    backtracking: bool


class _Problem(NamedTuple):
    """The callbacks, with closed-over arrays hoisted into the parameters."""

    cost: CostFn  # cost(x, u, t, cost_params_ext)
    dynamics: DynamicsFn


class _Iterate(NamedTuple):
    xs: jax.Array
    us: jax.Array
    cost: jax.Array
    lin: lqr.Linearization
    quad: lqr.Quadratization
    reg: jax.Array
    k_warm: jax.Array
    converged: jax.Array
    iterations: jax.Array


# ----------------------------------------------------------------------------------------------
# Rollouts, costs and derivatives.


def rollout(dynamics: DynamicsFn, x0: jax.Array, us: jax.Array, dynamics_params: Any, *, unroll: int | bool = 1) -> jax.Array:
    """States of an open-loop control sequence.

    Args:
        dynamics: dynamics(x, u, t, dynamics_params) -> next x.
        x0: (n,) initial state.
        us: (T, m) controls.
        dynamics_params: pytree passed to `dynamics`.
        unroll: `lax.scan` unroll.

    Returns:
        xs: (T+1, n).
    """

    def step(x, inputs):
        u, t = inputs
        return dynamics(x, u, t, dynamics_params), x

    ts = jnp.arange(us.shape[0], dtype=jnp.int32)
    x_T, xs = jax.lax.scan(step, x0, (us, ts), unroll=unroll)
    return jnp.concatenate([xs, x_T[None]], axis=0)


def _map_stages(fn, xs: jax.Array, us: jax.Array, concrete_time: bool):
    """fn(x_t, u_t, t) for t = 0..T-1, stacked.

    With concrete_time, a Python loop passes t as a constant: a cost written as
    `jnp.where(t == T, terminal(x), stage(x, u))` then has its terminal branch (often an MLP) removed
    from the stages by XLA, where `vmap` over a traced t would evaluate both branches at every step.
    """
    horizon = us.shape[0]
    if not concrete_time:
        return jax.vmap(fn)(xs[:horizon], us, jnp.arange(horizon, dtype=jnp.int32))
    outs = [fn(xs[t], us[t], np.int32(t)) for t in range(horizon)]
    return jax.tree.map(lambda *a: jnp.stack(a), *outs)


def trajectory_cost(
    cost: CostFn, xs: jax.Array, us: jax.Array, cost_params: Any, *, concrete_time: bool = False
) -> jax.Array:
    """J = sum_t cost(x_t, u_t, t) + cost(x_T, 0, T).

    Args:
        cost: cost(x, u, t, cost_params) -> ().
        xs: (T+1, n); us: (T, m).
        cost_params: pytree passed to `cost`.
        concrete_time: call the stages with constant t (see `ilqr`).

    Returns:
        () total cost.
    """
    horizon = us.shape[0]
    stage = _map_stages(lambda x, u, t: cost(x, u, t, cost_params), xs, us, concrete_time)
    terminal = cost(xs[-1], jnp.zeros_like(us[0]), jnp.asarray(horizon, jnp.int32), cost_params)
    return jnp.sum(stage) + terminal


def _linearize(dynamics: DynamicsFn, xs: jax.Array, us: jax.Array, dp: Any, reverse: bool = False) -> lqr.Linearization:
    ts = jnp.arange(us.shape[0], dtype=jnp.int32)
    # Forward mode pushes n + m tangents and works through any JAX code (MJX's solver loops
    # included); reverse mode pulls n cotangents, fewer, but cannot cross a while_loop.
    jac = (jax.jacrev if reverse else jax.jacfwd)(dynamics, argnums=(0, 1))
    a, b = jax.vmap(jac, in_axes=(0, 0, 0, None))(xs[:-1], us, ts, dp)
    return lqr.Linearization(a=a, b=b)


def _stage_derivatives(cost: CostFn, x: jax.Array, u: jax.Array, t: jax.Array, cp: Any):
    """Gradient and exact Hessian of one stage cost; forward-over-reverse, gradient as a by-product."""

    def grad_xu(x_, u_):
        g = jax.grad(cost, argnums=(0, 1))(x_, u_, t, cp)
        return g, g

    ((hxx, _), (hux, huu)), (gx, gu) = jax.jacfwd(grad_xu, argnums=(0, 1), has_aux=True)(x, u)
    return hxx, hux, huu, gx, gu


def _terminal_derivatives(cost: CostFn, x: jax.Array, m: int, horizon: int, cp: Any):
    u = jnp.zeros((m,), x.dtype)
    t = jnp.asarray(horizon, jnp.int32)

    def grad_x(x_):
        g = jax.grad(cost)(x_, u, t, cp)
        return g, g

    hxx, gx = jax.jacfwd(grad_x, has_aux=True)(x)
    return hxx, gx


def _quadratize(cost: CostFn, xs: jax.Array, us: jax.Array, cp: Any, concrete_time: bool) -> lqr.Quadratization:
    horizon, m = us.shape
    hxx, hux, huu, gx, gu = _map_stages(lambda x, u, t: _stage_derivatives(cost, x, u, t, cp), xs, us, concrete_time)
    txx, tx = _terminal_derivatives(cost, xs[-1], m, horizon, cp)
    sym = lambda h: 0.5 * (h + jnp.swapaxes(h, -1, -2))
    return lqr.Quadratization(xx=sym(hxx), ux=hux, uu=sym(huu), x=gx, u=gu, txx=sym(txx), tx=tx)


def _projected_gradient(us: jax.Array, grad: jax.Array, lo: jax.Array, hi: jax.Array, bounded: bool) -> jax.Array:
    if not bounded:
        return grad
    return us - jnp.clip(us - grad, lo, hi)


def _costate_gradient(lin: lqr.Linearization, quad: lqr.Quadratization, unroll: int | bool) -> jax.Array:
    """dJ/du (T, m) by the adjoint recursion lambda_t = l_x + A^T lambda_{t+1}."""

    def step(lam, inputs):
        a, b, cx, cu = inputs
        return cx + a.T @ lam, cu + b.T @ lam

    _, grad = jax.lax.scan(step, quad.tx, (lin.a, lin.b, quad.x, quad.u), reverse=True, unroll=unroll)
    return grad


# ----------------------------------------------------------------------------------------------
# The forward iterations.


def _retry(attempt, arg0, bump, max_retries: int, differentiable: bool):
    """attempt(arg0), then attempt(bump(arg)) while the result is not `.ok`, at most 1 + max_retries calls.

    `attempt` appears once in the program (a loop whose first pass is the first try), which halves
    the compiled size of a backward pass with retries. Returns (the last arg, its result).
    """
    out_shape = jax.eval_shape(attempt, arg0)
    dummy = jax.tree.map(lambda s: jnp.zeros(s.shape, s.dtype), out_shape)
    init = (arg0, dummy, jnp.zeros((), jnp.int32))

    def go(c):
        _, out, i = c
        return (i == 0) | (~out.ok & (i <= max_retries))

    def body(c):
        arg, _, i = c
        arg = jax.tree.map(lambda a, b: jnp.where(i == 0, a, b), arg, bump(arg))
        return arg, attempt(arg), i + 1

    if not differentiable:
        arg, out, _ = jax.lax.while_loop(go, body, init)
        return arg, out
    # Reverse-mode autodiff needs a fixed trip count; lax.cond still runs only the taken branch.
    step = lambda c, _: (jax.lax.cond(go(c), body, lambda c_: c_, c), None)
    (arg, out, _), _ = jax.lax.scan(step, init, None, length=1 + max_retries)
    return arg, out


def _make_control_solve(opts: _Options, reg: jax.Array) -> lqr.ControlSolve:
    def solve(quu, qu, qux, data):
        m = quu.shape[-1]
        quu_reg = quu + reg * jnp.eye(m, dtype=quu.dtype)
        if opts.bounded:
            # Only the free blocks must be positive definite (Tassa et al. 2014): a control pushed
            # onto its bound may well sit in a direction of negative curvature.
            lo_d, hi_d, k_warm = data
            sol = boxqp.box_qp(
                quu_reg, qu, lo_d, hi_d, k_warm, num_iterations=opts.box_qp_iterations,
                differentiable=opts.unrolled_gradient,
            )
            k, ok = sol.d, sol.ok
            gain = -linalg.cho_solve(sol.chol, jnp.where(sol.free[:, None], qux, 0.0))
        else:
            chol, ok = linalg.checked_cholesky(quu_reg, differentiable=opts.unrolled_gradient)
            kk = -linalg.cho_solve(chol, jnp.concatenate([qu[:, None], qux], axis=1))
            k, gain = kk[:, 0], kk[:, 1:]
        # A failed factorisation must not leak NaN into the value recursion of later steps.
        ok = ok & jnp.all(jnp.isfinite(k)) & jnp.all(jnp.isfinite(gain))
        return jnp.where(ok, k, 0.0), jnp.where(ok, gain, 0.0), ok, None

    return solve


def _line_search_rollout(problem: _Problem, opts: _Options, x0, it: _Iterate, k, gain, alpha, lo, hi, dp):
    def step(x, inputs):
        x_ref, u_ref, k_t, gain_t, t, lo_t, hi_t = inputs
        u = u_ref + alpha * k_t + gain_t @ (x - x_ref)
        if opts.bounded:
            u = jnp.clip(u, lo_t, hi_t)
        return problem.dynamics(x, u, t, dp), (x, u)

    horizon = it.us.shape[0]
    ts = jnp.arange(horizon, dtype=jnp.int32)
    if not opts.bounded:
        lo = hi = jnp.zeros_like(it.us)
    x_T, (xs, us) = jax.lax.scan(step, x0, (it.xs[:-1], it.us, k, gain, ts, lo, hi), unroll=opts.unroll)
    return jnp.concatenate([xs, x_T[None]], axis=0), us


def _safe_cost(c: jax.Array) -> jax.Array:
    return jnp.where(jnp.isfinite(c), c, jnp.inf)


def _iterate(problem: _Problem, opts: _Options, x0, cp, dp, lo, hi, it: _Iterate, _):
    dtype = it.cost.dtype
    differentiable = opts.unrolled_gradient

    data = (lo - it.us, hi - it.us, it.k_warm) if opts.bounded else None

    def attempt(reg):
        return lqr.backward_pass(it.lin, it.quad, _make_control_solve(opts, reg), data, costate=True, unroll=opts.unroll)

    bump = lambda reg: jnp.clip(reg * opts.reg_factor, opts.reg_min, opts.reg_max)
    reg, bw = _retry(attempt, it.reg, bump, opts.max_retries, differentiable)

    grad_norm = jnp.max(jnp.abs(_projected_gradient(it.us, bw.grad_u, lo, hi, opts.bounded)))
    at_optimum = grad_norm <= opts.grad_tol

    alphas = jnp.asarray(opts.alphas, dtype)
    floor = 100.0 * jnp.finfo(dtype).eps * jnp.abs(it.cost)

    def trial(a):
        xs_a, us_a = _line_search_rollout(problem, opts, x0, it, bw.k, bw.gain, a, lo, hi, dp)
        return xs_a, us_a, _safe_cost(trajectory_cost(problem.cost, xs_a, us_a, cp, concrete_time=opts.concrete_time))

    def is_good(a, c):
        expected = a * bw.expected[0] + a**2 * bw.expected[1]  # predicted change (<= 0)
        return bw.ok & (c < it.cost) & (it.cost - c >= -opts.armijo * expected)

    # At the rounding floor of J a cost comparison cannot rank steps any more; there a full step
    # whose predicted and actual changes are both within rounding is taken (the gradient test then
    # decides convergence). Without this, J-based line searches stall at |grad| ~ sqrt(eps |J|).
    def floor_ok(c):
        return bw.ok & (jnp.abs(alphas[0] * bw.expected[0] + alphas[0] ** 2 * bw.expected[1]) <= floor) & (
            jnp.abs(it.cost - c) <= floor)

    if opts.backtracking:
        # One step size at a time, largest first, stopping at the first acceptable one: on a
        # compute-bound device (CPU) this usually costs one rollout instead of len(alphas).
        def cond(c):
            i, found = c[0], c[1]
            return (i < len(opts.alphas)) & ~found & ~it.converged & ~at_optimum

        def body(c):
            i, _, floor_b, xs_b, us_b, cost_b = c
            xs_a, us_a, c_a = trial(alphas[i])
            good_a = is_good(alphas[i], c_a)
            floor_a = (i == 0) & floor_ok(c_a)
            keep = good_a | floor_a
            pick_b = lambda p, q: jnp.where(keep, p, q)  # noqa: E731
            return (i + 1, good_a, floor_b | floor_a, pick_b(xs_a, xs_b), pick_b(us_a, us_b), pick_b(c_a, cost_b))

        init = (jnp.int32(0), jnp.bool_(False), jnp.bool_(False), it.xs, it.us, it.cost)
        _, any_good, at_floor, new_xs, new_us, new_cost = jax.lax.while_loop(cond, body, init)
    else:
        # Line search over all step sizes at once (free where the device is latency-bound).
        trial_xs, trial_us, trial_cost = jax.vmap(trial)(alphas)
        good = jax.vmap(is_good)(alphas, trial_cost)
        any_good = jnp.any(good)
        at_floor = floor_ok(trial_cost[0])
        best = jnp.where(any_good, jnp.argmin(jnp.where(good, trial_cost, jnp.inf)), 0)
        new_xs, new_us, new_cost = trial_xs[best], trial_us[best], trial_cost[best]
    descent = any_good & ~at_optimum & ~it.converged
    accepted = (any_good | at_floor) & ~at_optimum & ~it.converged

    # Linearise the candidate; its derivatives are the next iteration's model.
    new_lin = _linearize(problem.dynamics, new_xs, new_us, dp, opts.reverse_jacobian)
    new_quad = _quadratize(problem.cost, new_xs, new_us, cp, opts.concrete_time)
    if opts.exact_hessian:
        new_quad = _hamiltonian_lq(problem, new_xs, new_us, new_lin, new_quad, dp)

    # A tiny decrease means convergence only for a nearly undamped (Newton-like) step: a heavily
    # regularised step is short because of mu, not because the iterate is optimal.
    small_step = descent & (it.cost - new_cost <= opts.cost_tol * jnp.abs(it.cost)) & (reg <= 100.0 * opts.reg_min)
    reg_next = jnp.where(
        accepted,
        jnp.maximum(reg / opts.reg_factor, opts.reg_min),
        jnp.minimum(reg * opts.reg_factor, opts.reg_max),
    )
    pick = lambda a, b: jax.tree.map(lambda p, q: jnp.where(accepted, p, q), a, b)
    running = ~it.converged
    out = _Iterate(
        xs=pick(new_xs, it.xs),
        us=pick(new_us, it.us),
        cost=pick(new_cost, it.cost),
        lin=pick(new_lin, it.lin),
        quad=pick(new_quad, it.quad),
        reg=jnp.where(running & ~at_optimum, reg_next, it.reg),
        k_warm=jnp.where(running, bw.k, it.k_warm),
        converged=it.converged | at_optimum | small_step,
        iterations=it.iterations + (running & ~at_optimum).astype(jnp.int32),
    )
    return out, None


def _solve_full(problem: _Problem, opts: _Options, x0, us_init, cp, dp, lo, hi):
    """The iterations; returns the ILQRResult and the derivatives at the solution."""
    dtype = x0.dtype
    us0 = jnp.clip(us_init, lo, hi) if opts.bounded else us_init
    xs0 = rollout(problem.dynamics, x0, us0, dp, unroll=opts.unroll)
    cost0 = trajectory_cost(problem.cost, xs0, us0, cp, concrete_time=opts.concrete_time)
    lin0 = _linearize(problem.dynamics, xs0, us0, dp, opts.reverse_jacobian)
    quad0 = _quadratize(problem.cost, xs0, us0, cp, opts.concrete_time)
    if opts.exact_hessian:
        quad0 = _hamiltonian_lq(problem, xs0, us0, lin0, quad0, dp)
    init = _Iterate(
        xs=xs0,
        us=us0,
        cost=_safe_cost(cost0),
        lin=lin0,
        quad=quad0,
        reg=jnp.asarray(opts.reg_init, dtype),
        k_warm=jnp.zeros_like(us0),
        converged=jnp.array(False),
        iterations=jnp.zeros((), jnp.int32),
    )
    body = functools.partial(_iterate, problem, opts, x0, cp, dp, lo, hi)
    if opts.early_exit and not opts.unrolled_gradient:
        # Same result as the scan below (a converged problem stops changing), but the loop ends
        # once every problem of a vmapped batch has converged.
        def go(c):
            return (c[1] < opts.num_iterations) & ~c[0].converged

        def step(c):
            return body(c[0], None)[0], c[1] + 1

        it, _ = jax.lax.while_loop(go, step, (init, jnp.zeros((), jnp.int32)))
    else:
        it, _ = jax.lax.scan(body, init, None, length=opts.num_iterations)
    # Steps at the rounding floor may raise J by rounding; never return worse than the guess.
    worse = it.cost > init.cost
    back = lambda a, b: jax.tree.map(lambda p, q: jnp.where(worse, q, p), a, b)
    it = it._replace(xs=back(it.xs, init.xs), us=back(it.us, init.us), cost=back(it.cost, init.cost),
                     lin=back(it.lin, init.lin), quad=back(it.quad, init.quad))

    grad = _costate_gradient(it.lin, it.quad, opts.unroll)
    grad_norm = jnp.max(jnp.abs(_projected_gradient(it.us, grad, lo, hi, opts.bounded)))
    grad_norm = jnp.where(jnp.isfinite(grad_norm), grad_norm, jnp.inf)
    if opts.bounded:
        active = (it.us <= lo) | (it.us >= hi)
    else:
        active = jnp.zeros(it.us.shape, bool)
    res = ILQRResult(
        xs=it.xs,
        us=it.us,
        cost=jnp.where(jnp.isfinite(it.cost), it.cost, cost0),
        iterations=it.iterations,
        converged=it.converged | (grad_norm <= opts.grad_tol),
        grad_norm=grad_norm,
        reg=it.reg,
        active=active,
        cost_init=cost0,
    )
    return res, it.lin, it.quad


def _solve(problem: _Problem, opts: _Options, x0, us_init, cp, dp, lo, hi) -> ILQRResult:
    return _solve_full(problem, opts, x0, us_init, cp, dp, lo, hi)[0]


# ----------------------------------------------------------------------------------------------
# The implicit gradient.


def _hamiltonian_lq(problem: _Problem, xs, us, lin, quad, dp):
    """The exact Hamiltonian Hessians along (xs, us), given the dynamics Jacobians and cost derivatives there."""
    horizon, m = us.shape

    def costate_step(lam, inputs):
        a, cx = inputs
        return cx + a.T @ lam, lam  # emits lambda_{t+1} for stage t

    _, lam_next = jax.lax.scan(costate_step, quad.tx, (lin.a, quad.x), reverse=True)

    def dyn_hessian(x, u, t, lam):
        # Hessian of lambda^T f(x, u): the dynamics' second-order term, forward-over-reverse.
        h = lambda x_, u_: lam @ problem.dynamics(x_, u_, t, dp)
        return jax.hessian(h, argnums=(0, 1))(x, u)

    ts = jnp.arange(horizon, dtype=jnp.int32)
    (fxx, _), (fux, fuu) = jax.vmap(dyn_hessian)(xs[:-1], us, ts, lam_next)
    sym = lambda h: 0.5 * (h + jnp.swapaxes(h, -1, -2))
    ham = quad._replace(xx=quad.xx + sym(fxx), ux=quad.ux + fux, uu=quad.uu + sym(fuu))
    return ham


# Regularisations tried, in order, if the reduced Hessian's factorisation fails (relative to the
# largest diagonal entry of Q_uu at that step).
_GRAD_REGS = (0.0, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2)


def _solve_reduced_hessian(problem: _Problem, xs, us, lin, quad, free, rhs, dp, unroll, *, quad_is_exact: bool):
    """w = H_FF^{-1} rhs_F (w zero off F) by one time-varying LQR solve with Hamiltonian Hessians.

    `quad` holds the cost derivatives at (xs, us); with quad_is_exact its Hessians already are the
    Hamiltonian's (the forward iterations ran with hessian="exact").
    """
    ham = quad if quad_is_exact else _hamiltonian_lq(problem, xs, us, lin, quad, dp)
    quad = ham._replace(x=jnp.zeros_like(ham.x), u=-jnp.where(free, rhs, 0.0), tx=jnp.zeros_like(ham.tx))

    def control_solve_for(rel_reg):
        def solve(quu, qu, qux, free_t):
            m = quu.shape[-1]
            scale = jnp.max(jnp.abs(jnp.diagonal(quu)))
            hreg = boxqp.masked_hessian(quu + rel_reg * scale * jnp.eye(m, dtype=quu.dtype), free_t)
            chol = linalg.cholesky(hreg)
            kk = -linalg.cho_solve(chol, jnp.where(free_t[:, None], jnp.concatenate([qu[:, None], qux], axis=1), 0.0))
            ok = linalg.is_factor_ok(chol) & jnp.all(jnp.isfinite(kk))
            kk = jnp.where(ok, kk, 0.0)
            return kk[:, 0], kk[:, 1:], ok, None

        return solve

    def attempt(i):
        rel_reg = jnp.asarray(_GRAD_REGS, us.dtype)[i]
        return lqr.backward_pass(lin, quad, control_solve_for(rel_reg), free, unroll=unroll)

    _, bw = _retry(attempt, jnp.zeros((), jnp.int32), lambda i: i + 1, len(_GRAD_REGS) - 1, False)
    _, w = lqr.forward_pass(lin, bw.k, bw.gain, jnp.zeros_like(xs[0]), unroll=unroll)
    return jnp.where(free, w, 0.0)


def _sub_cotangent(a: jax.Array, b: jax.Array) -> jax.Array:
    # Integer leaves of the parameters carry float0 cotangents, which support no arithmetic.
    if a.dtype == jax.dtypes.float0:
        return a
    return a - b


def _make_implicit_solver(problem: _Problem, opts: _Options):
    @jax.custom_vjp
    def solve(x0, us_init, cp, dp, lo, hi):
        return _solve(problem, opts, x0, us_init, cp, dp, lo, hi)

    def fwd(x0, us_init, cp, dp, lo, hi):
        res, lin, quad = _solve_full(problem, opts, x0, us_init, cp, dp, lo, hi)
        return res, (x0, cp, dp, lo, hi, res.xs, res.us, res.active, lin, quad, jnp.zeros_like(us_init))

    def bwd(residuals, ct: ILQRResult):
        x0, cp, dp, lo, hi, xs, us, active, lin, quad, us_init_bar = residuals
        theta = (x0, cp, dp)

        def objective(u, th):
            x0_, cp_, dp_ = th
            xs_ = rollout(problem.dynamics, x0_, u, dp_, unroll=opts.unroll)
            return trajectory_cost(problem.cost, xs_, u, cp_, concrete_time=opts.concrete_time)

        def outputs(u, th):
            x0_, cp_, dp_ = th
            xs_ = rollout(problem.dynamics, x0_, u, dp_, unroll=opts.unroll)
            return xs_, trajectory_cost(problem.cost, xs_, u, cp_, concrete_time=opts.concrete_time)

        # What reaches u* and theta directly through xs = rollout(u*) and cost = J(u*).
        _, vjp_out = jax.vjp(outputs, us, theta)
        u_direct, theta_direct = vjp_out((ct.xs, ct.cost))
        u_bar = ct.us + u_direct

        free = ~active
        w = _solve_reduced_hessian(
            problem, xs, us, lin, quad, free, u_bar, dp, opts.unroll, quad_is_exact=opts.exact_hessian
        )

        # -d/dtheta <dJ/du(u*, theta), w>: reverse over a directional derivative.
        def directional(th):
            return jax.jvp(lambda u: objective(u, th), (us,), (w,))[1]

        _, vjp_dir = jax.vjp(directional, theta)
        (theta_implicit,) = vjp_dir(jnp.ones((), us.dtype))
        theta_bar = jax.tree.map(_sub_cotangent, theta_direct, theta_implicit)

        if opts.bounded:
            # Clamped controls follow their bound; the free ones respond through H_FC.
            hw = jax.jvp(lambda u: jax.grad(objective)(u, theta), (us,), (w,))[1]
            bound_bar = jnp.where(active, u_bar - hw, 0.0)
            at_lo = us <= lo
            lo_bar = jnp.where(at_lo, bound_bar, 0.0)
            hi_bar = jnp.where(at_lo, 0.0, bound_bar)
        else:
            lo_bar, hi_bar = jnp.zeros_like(lo), jnp.zeros_like(hi)
        return (theta_bar[0], us_init_bar, theta_bar[1], theta_bar[2], lo_bar, hi_bar)

    solve.defvjp(fwd, bwd)
    return solve


# ----------------------------------------------------------------------------------------------
# The entry point.


def _check_bounds(name: str, value, shape, dtype):
    arr = jnp.asarray(value, dtype)
    try:
        return jnp.broadcast_to(arr, shape)
    except ValueError:
        raise ValueError(f"ilqr: {name} must broadcast to us's shape {shape} (T, m); got shape {arr.shape}") from None


def ilqr(
    cost: CostFn,
    dynamics: DynamicsFn,
    x0: jax.Array,
    us_init: jax.Array,
    cost_params: Any = None,
    dynamics_params: Any = None,
    *,
    num_iterations: int,
    u_min: jax.Array | float | None = None,
    u_max: jax.Array | float | None = None,
    gradient: str = "implicit",
    hessian: str = "gauss_newton",
    grad_tol: float = 1e-6,
    cost_tol: float | None = None,
    reg_init: float = 1e-6,
    reg_min: float = 1e-8,
    reg_max: float = 1e8,
    reg_factor: float = 10.0,
    max_retries: int = 4,
    line_search: tuple[float, ...] = (1.0, 0.5, 0.25, 0.1, 0.02),
    armijo: float = 1e-4,
    box_qp_iterations: int | None = None,
    unroll: int | bool = 1,
    concrete_time: bool = True,
    jacobian: str = "fwd",
    early_exit: bool = True,
    line_search_mode: str = "parallel",
) -> ILQRResult:
    """Solves min_us J(us) subject to the dynamics and u_min <= u <= u_max by iLQR.

    Example::

        res = ilqr(cost, dynamics, x0, jnp.zeros((T, m)), cost_params, dyn_params,
                   num_iterations=10, u_min=-1.0, u_max=1.0)
        action = res.us[0]

    Args:
        cost: cost(x (n,), u (m,), t, cost_params) -> (); stage cost for t < T, terminal at t = T
            (called with u = zeros(m)). Any JAX function, e.g. a Flax MLP's apply.
        dynamics: dynamics(x (n,), u (m,), t, dynamics_params) -> (n,) next state.
        x0: (n,) initial state (float32 or float64; sets the working dtype).
        us_init: (T, m) initial guess; projected onto the bounds first.
        cost_params: pytree passed to `cost` (differentiable).
        dynamics_params: pytree passed to `dynamics` (differentiable).
        num_iterations: static iteration budget, >= 1.
        u_min, u_max: control bounds broadcastable to (T, m) (scalar, (m,) or (T, m)); None for
            unbounded. Differentiable (the cotangent reaches controls clamped at the bound).
        gradient: "implicit" (default; exact at a converged solution, memory independent of
            num_iterations) or "unrolled" (autodiff through every iteration, for testing).
        hessian: the model of the forward iterations. "gauss_newton" (default; iLQR) leaves out
            the dynamics' second derivatives: cheaper, linear convergence near the solution.
            "exact" adds them (lambda_{t+1}^T f'' with the costates lambda), making each
            iteration a regularised Newton step on J(us): quadratic convergence near a minimum, for
            about twice the derivative work. The gradient pass always uses the exact Hessian.
        grad_tol: converged when the max-norm of the projected gradient is at most this.
        cost_tol: converged when an accepted step taken with mu <= 100 * reg_min lowers J by at
            most cost_tol * |J|; default 10 * machine epsilon of the dtype.
        reg_init, reg_min, reg_max, reg_factor: Levenberg-Marquardt schedule for mu (absolute,
            added to Q_uu): divided by reg_factor after a successful step, multiplied otherwise.
        max_retries: backward passes retried with a larger mu when Q_uu + mu I is not positive
            definite, per iteration.
        line_search: step sizes alpha, largest first.
        line_search_mode: "parallel" (default) rolls out every step size at once (vmap) and takes
            the acceptable one of lowest cost: free where the device is latency-bound (GPU).
            "backtracking" tries them one at a time and takes the first acceptable one: usually one
            rollout instead of len(line_search), cheaper where the device is compute-bound (CPU).
            "auto" picks backtracking on the CPU backend and parallel elsewhere. The two can take
            different (both acceptable) steps, so solutions agree to the convergence tolerance.
        armijo: a step is taken only if it achieves this fraction of the predicted decrease.
        box_qp_iterations: projected-Newton iterations per box QP; default 1 for m = 1 (exact)
            and m + 1 otherwise, at most 8.
        unroll: `lax.scan` unroll for the loops over time (True unrolls fully: faster at small T
            on accelerators, slower to compile).
        concrete_time: evaluate the stage costs and their derivatives in a Python loop over t with
            constant t (default) instead of a vmap over a traced t. A cost that picks its terminal
            part with `jnp.where(t == T, ...)` then evaluates that part (e.g. an MLP) only at T: XLA
            drops the dead branch. Compiled size grows with T; set False for long horizons.
        jacobian: "fwd" (default; n + m forward-mode tangents, works through while loops such
            as MJX's solver) or "rev" (n reverse-mode cotangents: fewer passes for MLP dynamics).
        early_exit: stop iterating once the problem (under vmap: every problem of the batch) has
            converged. The result is the same as running the whole budget, since converged
            problems stop changing; only time is saved. Ignored with gradient="unrolled".

    Returns:
        An `ILQRResult`. `jax.grad` / `jax.vjp` of any function of its xs, us and cost works with
        respect to x0, cost_params, dynamics_params (and the bounds).

    Raises:
        ValueError: for inconsistent shapes or settings; the message names the input.

    Closed-over arrays in `cost` or `dynamics` are hoisted into the parameters, so they are
    differentiated correctly too; still, passing them as parameters is clearer.
    """
    if not isinstance(num_iterations, (int, np.integer)) or num_iterations < 1:
        raise ValueError(f"ilqr: num_iterations must be a Python int >= 1, got {num_iterations!r}")
    if hessian not in ("gauss_newton", "exact"):
        raise ValueError(f"ilqr: hessian must be 'gauss_newton' or 'exact', got {hessian!r}")
    if jacobian not in ("fwd", "rev"):
        raise ValueError(f"ilqr: jacobian must be 'fwd' or 'rev', got {jacobian!r}")
    if gradient not in ("implicit", "unrolled"):
        raise ValueError(f"ilqr: gradient must be 'implicit' or 'unrolled', got {gradient!r}")
    x0 = jnp.asarray(x0)
    us_init = jnp.asarray(us_init)
    if x0.ndim != 1:
        raise ValueError(f"ilqr: x0 must have shape (n,), got {x0.shape}")
    if us_init.ndim != 2 or us_init.shape[0] < 1:
        raise ValueError(f"ilqr: us_init must have shape (T, m) with T >= 1, got {us_init.shape}")
    dtype = jnp.result_type(x0.dtype, us_init.dtype, jnp.float32)
    if not jnp.issubdtype(dtype, jnp.floating):
        raise ValueError(f"ilqr: x0 and us_init must be floating point, got {x0.dtype} and {us_init.dtype}")
    x0 = x0.astype(dtype)
    us_init = us_init.astype(dtype)
    if not line_search or any(not (0 < a <= 1) for a in line_search):
        raise ValueError(f"ilqr: line_search must be a non-empty tuple of step sizes in (0, 1], got {line_search!r}")
    horizon, m = us_init.shape

    bounded = u_min is not None or u_max is not None
    if bounded:
        lo = _check_bounds("u_min", -jnp.inf if u_min is None else u_min, us_init.shape, dtype)
        hi = _check_bounds("u_max", jnp.inf if u_max is None else u_max, us_init.shape, dtype)
    else:
        lo = hi = jnp.zeros((horizon, m), dtype)  # unused placeholders keep one code path for the VJP
    if box_qp_iterations is None:
        box_qp_iterations = 1 if m == 1 else min(m + 1, 8)
    if cost_tol is None:
        cost_tol = 10.0 * float(jnp.finfo(dtype).eps)
    if line_search_mode not in ("parallel", "backtracking", "auto"):
        raise ValueError(f"ilqr: line_search_mode must be 'parallel', 'backtracking' or 'auto', got {line_search_mode!r}")
    if line_search_mode == "backtracking" and gradient == "unrolled":
        raise ValueError("ilqr: line_search_mode='backtracking' is a while loop, which gradient='unrolled' cannot "
                         "differentiate; use 'parallel' (or the implicit gradient)")
    backtracking = line_search_mode == "backtracking" or (
        line_search_mode == "auto" and gradient != "unrolled" and jax.default_backend() == "cpu")

    # Hoist closed-over arrays (tracers included) into explicit parameters so that custom_vjp
    # differentiates them and vmap sees them.
    t0 = jnp.zeros((), jnp.int32)
    cost_conv, cost_consts = jax.closure_convert(cost, x0, us_init[0], t0, cost_params)
    dyn_conv, dyn_consts = jax.closure_convert(dynamics, x0, us_init[0], t0, dynamics_params)
    problem = _Problem(
        cost=lambda x, u, t, p: cost_conv(x, u, t, p[0], *p[1]),
        dynamics=lambda x, u, t, p: dyn_conv(x, u, t, p[0], *p[1]),
    )
    cp = (cost_params, tuple(cost_consts))
    dp = (dynamics_params, tuple(dyn_consts))

    opts = _Options(
        num_iterations=int(num_iterations),
        bounded=bounded,
        grad_tol=float(grad_tol),
        cost_tol=float(cost_tol),
        reg_init=float(reg_init),
        reg_min=float(reg_min),
        reg_max=float(reg_max),
        reg_factor=float(reg_factor),
        max_retries=int(max_retries),
        alphas=tuple(float(a) for a in line_search),
        armijo=float(armijo),
        box_qp_iterations=int(box_qp_iterations),
        unroll=unroll,
        unrolled_gradient=gradient == "unrolled",
        exact_hessian=hessian == "exact",
        concrete_time=bool(concrete_time),
        reverse_jacobian=jacobian == "rev",
        early_exit=bool(early_exit),
        backtracking=backtracking,
    )
    if gradient == "unrolled":
        return _solve(problem, opts, x0, us_init, cp, dp, lo, hi)
    return _make_implicit_solver(problem, opts)(x0, us_init, cp, dp, lo, hi)
