"""Small dense symmetric positive-definite solves, written out for tiny matrices.

iLQR factorises one m x m matrix per time step (m = number of controls, 1 to 6 in our tasks). For
such sizes a LAPACK / cuSOLVER call per matrix costs far more than the arithmetic, and on a GPU each
one is a separate kernel that XLA cannot fuse. Below a size limit the Cholesky factorisation and the
triangular solves are therefore written out element by element as plain `jnp` arithmetic, which XLA
fuses with the surrounding work; above it they fall back to `jnp.linalg`.

A matrix that is not positive definite gives non-finite factors (the square root of a negative pivot
is NaN) on both paths, which is how callers detect failure: `is_factor_ok`.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl

# Sizes up to this are written out (m^3 / 6 scalar operations); larger ones go to jnp.linalg.
UNROLL_MAX = 8


def cholesky(a: jax.Array) -> jax.Array:
    """Lower Cholesky factor of a symmetric matrix.

    Args:
        a: (..., m, m) symmetric; only the lower triangle is read.

    Returns:
        (..., m, m) lower-triangular L with L L^T = a; non-finite entries if `a` is not positive definite.
    """
    m = a.shape[-1]
    if m > UNROLL_MAX:
        return jnp.linalg.cholesky(a)
    rows: list[list[jax.Array]] = [[None] * m for _ in range(m)]  # type: ignore[list-item]
    for j in range(m):
        s = a[..., j, j]
        for k in range(j):
            s = s - rows[j][k] * rows[j][k]
        # sqrt of a negative pivot is NaN: the failure signal. No clamping here on purpose.
        d = jnp.sqrt(s)
        rows[j][j] = d
        for i in range(j + 1, m):
            s = a[..., i, j]
            for k in range(j):
                s = s - rows[i][k] * rows[j][k]
            rows[i][j] = s / d
    zero = jnp.zeros_like(a[..., 0, 0])
    return jnp.stack(
            [jnp.stack([rows[i][j] if j <= i else zero for j in range(m)], axis=-1) for i in range(m)],
            axis=-2,
    )


def cho_solve(chol: jax.Array, b: jax.Array) -> jax.Array:
    """Solves (L L^T) x = b given the lower Cholesky factor L.

    Args:
        chol: (m, m) lower-triangular factor from `cholesky`.
        b: (m,) or (m, k) right-hand side.

    Returns:
        x with the shape of b.
    """
    m = chol.shape[-1]
    if m > UNROLL_MAX:
        return jsl.cho_solve((chol, True), b)
    # Forward substitution L y = b, then back substitution L^T x = y, row by row.
    ys: list[jax.Array] = []
    for i in range(m):
        s = b[i]
        for k in range(i):
            s = s - chol[i, k] * ys[k]
        ys.append(s / chol[i, i])
    xs: list[jax.Array] = [None] * m  # type: ignore[list-item]
    for i in reversed(range(m)):
        s = ys[i]
        for k in range(i + 1, m):
            s = s - chol[k, i] * xs[k]
        xs[i] = s / chol[i, i]
    return jnp.stack(xs, axis=0)


def is_factor_ok(chol: jax.Array) -> jax.Array:
    """True where a Cholesky factor is usable: all entries finite and a positive diagonal."""
    diag = jnp.diagonal(chol, axis1=-2, axis2=-1)
    return jnp.all(jnp.isfinite(chol), axis=(-2, -1)) & jnp.all(diag > 0, axis=-1)


def checked_cholesky(a: jax.Array, *, differentiable: bool = False) -> tuple[jax.Array, jax.Array]:
    """Cholesky factor and whether it is usable.

    Args:
        a: (m, m) symmetric.
        differentiable: refactorise the identity where `a` is not positive definite, so that
            reverse-mode autodiff through a `where` on the result sees no NaN (the forward value
            then is the identity's factor). Twice the work; only for differentiating through
            iterations.

    Returns:
        chol (m, m) and ok ().
    """
    chol = cholesky(a)
    ok = is_factor_ok(chol)
    if differentiable:
        eye = jnp.eye(a.shape[-1], dtype=a.dtype)
        chol = cholesky(jnp.where(ok, a, eye))
    return chol, ok
