"""Time-varying LQR passes shared by the iLQR iterations and the implicit gradient.

Notation (as in `ilqr`): T steps, n states, m controls. A linear-quadratic problem in deviations
(dx, du) is

    minimise  sum_t [ 1/2 dx^T Hxx_t dx + du^T Hux_t dx + 1/2 du^T Huu_t du + hx_t^T dx + hu_t^T du ]
              + 1/2 dx_T^T Pxx dx_T + px^T dx_T
    s.t.      dx_{t+1} = A_t dx_t + B_t du_t,    dx_0 given,

and the Riccati recursion (`backward_pass`) returns the affine policy du_t = k_t + K_t dx_t. How
each step's control problem is solved is left to a callback (`ControlSolve`): the iLQR iterations
solve a regularised box QP there, the gradient pass a fixed-active-set solve.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

__all__ = ["Backward", "Linearization", "Quadratization", "backward_pass", "forward_pass"]


class Linearization(NamedTuple):
    """Dynamics Jacobians along a trajectory.

    Attributes:
        a: (T, n, n) df/dx.
        b: (T, n, m) df/du.
    """

    a: jax.Array
    b: jax.Array


class Quadratization(NamedTuple):
    """Stage cost derivatives along a trajectory (and the terminal ones).

    Attributes:
        xx: (T, n, n), ux: (T, m, n), uu: (T, m, m): second derivatives.
        x: (T, n), u: (T, m): first derivatives.
        txx: (n, n), tx: (n,): terminal second and first derivatives.
    """

    xx: jax.Array
    ux: jax.Array
    uu: jax.Array
    x: jax.Array
    u: jax.Array
    txx: jax.Array
    tx: jax.Array


class Backward(NamedTuple):
    """Output of `backward_pass`.

    Attributes:
        k: (T, m) feedforward terms.
        gain: (T, m, n) feedback gains K.
        ok: () bool, every step's control solve succeeded.
        expected: (2,) the model's predicted change of the objective for a step alpha is
            alpha * expected[0] + alpha^2 * expected[1].
        grad_u: (T, m) gradient of the objective with respect to the controls through the
            linearised dynamics (the costate recursion); zeros when not asked for.
        extra: (T, ...) whatever the control solve returned as its extra output.
    """

    k: jax.Array
    gain: jax.Array
    ok: jax.Array
    expected: jax.Array
    grad_u: jax.Array
    extra: Any


# (quu (m, m), qu (m,), qux (m, n), per-step data) -> (k (m,), K (m, n), ok (), extra)
ControlSolve = Callable[[jax.Array, jax.Array, jax.Array, Any], tuple[jax.Array, jax.Array, jax.Array, Any]]


def _sym(a: jax.Array) -> jax.Array:
    return 0.5 * (a + a.T)


def backward_pass(
    lin: Linearization,
    quad: Quadratization,
    control_solve: ControlSolve,
    step_data: Any,
    *,
    costate: bool = False,
    unroll: int | bool = 1,
) -> Backward:
    """Riccati recursion from t = T-1 down to 0.

    Args:
        lin: dynamics Jacobians, (T, n, n) and (T, n, m).
        quad: cost derivatives (`Quadratization`).
        control_solve: solves one step's control problem from (Quu, Qu, Qux, step_data[t]).
        step_data: pytree with leading axis T handed to `control_solve`.
        costate: also run lambda_t = hx_t + A_t^T lambda_{t+1} and return dJ/du_t = hu_t + B_t^T lambda_{t+1}.
        unroll: `lax.scan` unroll.

    Returns:
        A `Backward`.
    """
    dtype = quad.tx.dtype

    def step(carry, inputs):
        vx, vxx, lam, ok, exp1, exp2 = carry
        a, b, cxx, cux, cuu, cx, cu, data = inputs
        qx = cx + a.T @ vx
        qu = cu + b.T @ vx
        vxx_b = vxx @ b
        qxx = cxx + a.T @ vxx @ a
        quu = cuu + b.T @ vxx_b
        qux = cux + vxx_b.T @ a
        k, gain, ok_t, extra = control_solve(_sym(quu), qu, qux, data)
        # Value update with the unregularised Quu (Tassa, Erez and Todorov 2012, eq. 11).
        quu_k = quu @ k
        vx_new = qx + gain.T @ (quu_k + qu) + qux.T @ k
        vxx_new = qxx + gain.T @ quu @ gain + gain.T @ qux + qux.T @ gain
        if costate:
            grad_u = cu + b.T @ lam
            lam_new = cx + a.T @ lam
        else:
            grad_u = jnp.zeros_like(cu)
            lam_new = lam
        carry = (vx_new, _sym(vxx_new), lam_new, ok & ok_t, exp1 + k @ qu, exp2 + 0.5 * k @ quu_k)
        return carry, (k, gain, grad_u, extra)

    init = (quad.tx, quad.txx, quad.tx, jnp.array(True), jnp.zeros((), dtype), jnp.zeros((), dtype))
    xs = (lin.a, lin.b, quad.xx, quad.ux, quad.uu, quad.x, quad.u, step_data)
    (_, _, _, ok, exp1, exp2), (k, gain, grad_u, extra) = jax.lax.scan(
        step, init, xs, reverse=True, unroll=unroll
    )
    return Backward(k=k, gain=gain, ok=ok, expected=jnp.stack([exp1, exp2]), grad_u=grad_u, extra=extra)


def forward_pass(
    lin: Linearization, k: jax.Array, gain: jax.Array, dx0: jax.Array, *, unroll: int | bool = 1
) -> tuple[jax.Array, jax.Array]:
    """Rolls the linear dynamics forward under du_t = k_t + K_t dx_t.

    Args:
        lin: (T, n, n) and (T, n, m) Jacobians.
        k: (T, m); gain: (T, m, n); dx0: (n,).
        unroll: `lax.scan` unroll.

    Returns:
        dxs (T+1, n) and dus (T, m).
    """

    def step(dx, inputs):
        a, b, k_t, gain_t = inputs
        du = k_t + gain_t @ dx
        return a @ dx + b @ du, (dx, du)

    dx_T, (dxs, dus) = jax.lax.scan(step, dx0, (lin.a, lin.b, k, gain), unroll=unroll)
    return jnp.concatenate([dxs, dx_T[None]], axis=0), dus
