"""dm_control's ``rewards.tolerance`` in JAX.

A re-implementation (not a copy) of ``dm_control.utils.rewards.tolerance`` with the same
sigmoids and the same conventions, so that our rewards equal dm_control's to float precision.
``bounds``, ``margin``, ``sigmoid`` and ``value_at_margin`` are Python constants (static); only
``x`` is traced.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

__all__ = ["tolerance", "SIGMOIDS"]

SIGMOIDS = (
    "gaussian",
    "hyperbolic",
    "long_tail",
    "reciprocal",
    "cosine",
    "linear",
    "quadratic",
    "tanh_squared",
)


def _sigmoid(x: jax.Array, value_at_1: float, sigmoid: str) -> jax.Array:
    """A bump that is 1 at ``x == 0`` and ``value_at_1`` at ``|x| == 1``.

    Args:
      x: distance outside the bounds in units of the margin, any shape, ``>= 0``.
      value_at_1: the output at ``x == 1``, in ``(0, 1)`` (``[0, 1)`` for the cosine,
        linear and quadratic sigmoids).
      sigmoid: one of ``SIGMOIDS``.

    Returns:
      Values in ``[0, 1]``, the shape of ``x``.
    """
    if sigmoid in ("cosine", "linear", "quadratic"):
        if not 0.0 <= value_at_1 < 1.0:
            raise ValueError(f"value_at_margin must be in [0, 1) for sigmoid {sigmoid!r}, got {value_at_1}")
    elif not 0.0 < value_at_1 < 1.0:
        raise ValueError(f"value_at_margin must be in (0, 1) for sigmoid {sigmoid!r}, got {value_at_1}")

    if sigmoid == "gaussian":
        scale = math.sqrt(-2.0 * math.log(value_at_1))
        return jnp.exp(-0.5 * (x * scale) ** 2)
    if sigmoid == "hyperbolic":
        scale = math.acosh(1.0 / value_at_1)
        return 1.0 / jnp.cosh(x * scale)
    if sigmoid == "long_tail":
        scale = math.sqrt(1.0 / value_at_1 - 1.0)
        return 1.0 / ((x * scale) ** 2 + 1.0)
    if sigmoid == "reciprocal":
        scale = 1.0 / value_at_1 - 1.0
        return 1.0 / (jnp.abs(x) * scale + 1.0)
    if sigmoid == "cosine":
        scaled = x * (math.acos(2.0 * value_at_1 - 1.0) / math.pi)
        return jnp.where(jnp.abs(scaled) < 1.0, (1.0 + jnp.cos(jnp.pi * scaled)) / 2.0, 0.0)
    if sigmoid == "linear":
        scaled = x * (1.0 - value_at_1)
        return jnp.where(jnp.abs(scaled) < 1.0, 1.0 - scaled, 0.0)
    if sigmoid == "quadratic":
        scaled = x * math.sqrt(1.0 - value_at_1)
        return jnp.where(jnp.abs(scaled) < 1.0, 1.0 - scaled**2, 0.0)
    if sigmoid == "tanh_squared":
        scale = math.atanh(math.sqrt(1.0 - value_at_1))
        return 1.0 - jnp.tanh(x * scale) ** 2
    raise ValueError(f"sigmoid must be one of {SIGMOIDS}, got {sigmoid!r}")


def tolerance(
    x: jax.Array,
    bounds: tuple[float, float] = (0.0, 0.0),
    margin: float = 0.0,
    sigmoid: str = "gaussian",
    value_at_margin: float = 0.1,
) -> jax.Array:
    """1 inside ``bounds``, falling off sigmoidally outside them (dm_control's ``tolerance``).

    With ``d`` the distance from ``x`` to the nearest bound, the result is 1 for
    ``lower <= x <= upper`` and ``sigmoid(d / margin)`` otherwise (0 when ``margin == 0``),
    where the sigmoid is scaled so that it equals ``value_at_margin`` at ``d == margin``.

    Args:
      x: values, any shape.
      bounds: inclusive ``(lower, upper)``; either may be infinite.
      margin: the distance over which the value falls to ``value_at_margin``; ``>= 0``.
      sigmoid: one of ``SIGMOIDS``.
      value_at_margin: the value at distance ``margin`` outside the bounds.

    Returns:
      Values in ``[0, 1]``, the shape of ``x``.

    Example:
      >>> float(tolerance(jnp.asarray(5.0), bounds=(10.0, float("inf")), margin=10.0,
      ...                 sigmoid="linear", value_at_margin=0.0))
      0.5
    """
    lower, upper = bounds
    if lower > upper:
        raise ValueError(f"bounds must have lower <= upper, got {bounds}")
    if margin < 0:
        raise ValueError(f"margin must be >= 0, got {margin}")
    x = jnp.asarray(x)
    in_bounds = (lower <= x) & (x <= upper)
    if margin == 0:
        return jnp.where(in_bounds, 1.0, 0.0).astype(x.dtype)
    distance = jnp.where(x < lower, lower - x, x - upper) / margin
    # Inside the bounds `distance` is negative or -inf; mask it so no inf reaches the sigmoid.
    distance = jnp.where(in_bounds, 0.0, distance)
    return jnp.where(in_bounds, 1.0, _sigmoid(distance, value_at_margin, sigmoid)).astype(x.dtype)
