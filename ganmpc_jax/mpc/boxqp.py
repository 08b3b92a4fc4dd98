"""A box-constrained quadratic program by projected Newton (Tassa, Mansard and Todorov, 2014).

Solves, for one small positive-definite H,

    minimise   q(d) = 1/2 d^T H d + g^T d      subject to   lo <= d <= hi,

the control step of control-limited DDP. Each iteration

  1. splits the variables into *clamped* (at a bound with the gradient pointing out of the box) and
     *free*;
  2. takes a Newton step on the free variables only, ``d_f <- d_f - H_ff^{-1} grad_f``;
  3. projects onto the box with a projected Armijo line search, all step sizes tried at once.

For a strictly convex q this finds the exact solution once the clamped set is right, which takes
one iteration when m = 1 or when warm-started near the answer (the usual case inside iLQR once the
trajectory settles). The iteration count is fixed and static; a converged iterate is a fixed point
(its Newton step is zero), so extra iterations change nothing.

The free-subspace matrix is kept m x m by putting the identity on the clamped rows and columns,
which makes H_ff^{-1} a masked full solve with the same shapes for every active set (no gathers).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ganmpc_jax.mpc import linalg

__all__ = ["BoxQPSolution", "box_qp", "masked_hessian"]

# Projected line search: step sizes tried at once, and the Armijo fraction.
_ALPHAS = (1.0, 0.5, 0.25, 0.1, 0.03, 0.01)
_ARMIJO = 0.1


class BoxQPSolution(NamedTuple):
    """Result of `box_qp`.

    Attributes:
        d: (m,) the minimiser.
        free: (m,) bool, variables not clamped at the solution.
        chol: (m, m) Cholesky factor of the free-subspace matrix `masked_hessian(H, free)`.
        ok: () bool, every free block met was positive definite (only those need to be: H may be
            indefinite along clamped directions). When False, `d` is the last good iterate.
    """

    d: jax.Array
    free: jax.Array
    chol: jax.Array
    ok: jax.Array


def masked_hessian(h: jax.Array, free: jax.Array) -> jax.Array:
    """H on the free block, the identity on clamped rows and columns.

    Args:
        h: (m, m) symmetric.
        free: (m,) bool.

    Returns:
        (m, m) matrix whose inverse applied to a vector that is zero on the clamped entries gives
        H_ff^{-1} on the free entries and zero elsewhere.
    """
    both = free[:, None] & free[None, :]
    return jnp.where(both, h, jnp.eye(h.shape[-1], dtype=h.dtype))


def _clamped(d: jax.Array, grad: jax.Array, lo: jax.Array, hi: jax.Array) -> jax.Array:
    return ((d <= lo) & (grad > 0)) | ((d >= hi) & (grad < 0))


def box_qp(
    h: jax.Array,
    g: jax.Array,
    lo: jax.Array,
    hi: jax.Array,
    d_init: jax.Array,
    *,
    num_iterations: int,
    differentiable: bool = False,
) -> BoxQPSolution:
    """Minimises 1/2 d^T H d + g^T d over lo <= d <= hi by projected Newton.

    Args:
        h: (m, m) symmetric; its free blocks must be positive definite (reported in `ok`).
        g: (m,) linear term.
        lo: (m,) lower bounds, lo <= hi (entries may be -inf).
        hi: (m,) upper bounds (entries may be +inf).
        d_init: (m,) warm start; projected onto the box first.
        num_iterations: static number of projected-Newton iterations, at least 1.
        differentiable: keep NaN out of reverse-mode autodiff through failed factorisations
            (`linalg.checked_cholesky`); only needed when differentiating through the solver.

    Returns:
        A `BoxQPSolution`. For a positive-definite H its entries are finite.
    """
    if num_iterations < 1:
        raise ValueError(f"box_qp: num_iterations must be >= 1, got {num_iterations}")
    alphas = jnp.asarray(_ALPHAS, dtype=h.dtype)

    def objective(d: jax.Array) -> jax.Array:
        return 0.5 * d @ (h @ d) + g @ d

    d = jnp.clip(d_init, lo, hi)
    ok = jnp.array(True)
    # A few iterations, written out: they sit inside the backward scan, and a nested loop would cost
    # a device-side loop per time step.
    for _ in range(num_iterations):
        grad = g + h @ d
        free = ~_clamped(d, grad, lo, hi)
        chol, ok_i = linalg.checked_cholesky(masked_hessian(h, free), differentiable=differentiable)
        ok &= ok_i
        step = jnp.where(ok, -linalg.cho_solve(chol, jnp.where(free, grad, 0.0)), 0.0)
        trial = jnp.clip(d[None, :] + alphas[:, None] * step[None, :], lo, hi)
        q0 = objective(d)
        q_trial = jax.vmap(objective)(trial)
        armijo = q_trial <= q0 + _ARMIJO * ((trial - d[None, :]) @ grad)
        armijo &= jnp.isfinite(q_trial) & ok
        # The largest step that passes (alphas decrease); keep d when none does.
        first = jnp.argmax(armijo)
        d = jnp.where(jnp.any(armijo), trial[first], d)
    grad = g + h @ d
    free = ~_clamped(d, grad, lo, hi)
    chol, ok_i = linalg.checked_cholesky(masked_hessian(h, free), differentiable=differentiable)
    ok &= ok_i
    return BoxQPSolution(d=d, free=free, chol=chol, ok=ok)
