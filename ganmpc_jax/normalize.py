"""Observation normaliser: per-feature mean and standard deviation as a pytree.

Every learned model in :mod:`ganmpc_jax.models` works on normalised inputs
``z = (x - mean) / std`` and, where it predicts a change of state, on a normalised
target ``(x' - x - mean_delta) / std_delta``. The statistics are data, not
parameters: they are computed once from demonstrations (:func:`fit_stats`) and
stored next to each model's weights, and every model's ``apply`` stops their
gradient, so that an optimiser never moves them.

Notation: ``n`` is the observation size, ``N`` a number of samples; a leading
``...`` means any number of batch axes.

Choices the paper leaves open:
  * The standard deviation is floored at ``std_floor`` (default ``1e-3``, in the
    units of the data). A feature that is (nearly) constant in the demonstrations
    would otherwise be divided by ~0 and blow up as soon as the imitator's own
    rollouts move it. ``1e-3`` is below the per-step change of every observation
    of the three DM Control tasks we use and far below their spread.
  * Optional per-sample ``weights`` let a fixed-capacity replay buffer with a
    validity mask be summarised inside ``jit`` (padding rows get weight 0).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

__all__ = [
    "NormStats",
    "TransitionStats",
    "denormalize",
    "fit_stats",
    "fit_transition_stats",
    "identity_stats",
    "identity_transition_stats",
    "normalize",
]

DEFAULT_STD_FLOOR = 1e-3


class NormStats(NamedTuple):
    """Per-feature statistics of some data.

    Attributes:
      mean: ``(n,)`` per-feature mean.
      std: ``(n,)`` per-feature standard deviation, already floored (> 0).
    """

    mean: jax.Array
    std: jax.Array


class TransitionStats(NamedTuple):
    """Statistics of a state-transition model's inputs and outputs.

    Attributes:
      obs: statistics of the observations ``x`` (the model's input).
      delta: statistics of the changes ``x' - x`` (the model's target).
    """

    obs: NormStats
    delta: NormStats


def identity_stats(n: int, dtype: jnp.dtype = jnp.float32) -> NormStats:
    """Statistics that make :func:`normalize` the identity: mean 0, std 1.

    Args:
      n: number of features.
      dtype: floating dtype of the arrays.

    Returns:
      ``NormStats`` with ``mean`` zeros ``(n,)`` and ``std`` ones ``(n,)``.
    """
    if n <= 0:
        raise ValueError(f"n must be a positive number of features, got {n}")
    return NormStats(mean=jnp.zeros((n,), dtype), std=jnp.ones((n,), dtype))


def identity_transition_stats(n: int, dtype: jnp.dtype = jnp.float32) -> TransitionStats:
    """``TransitionStats`` whose observation and delta statistics are both identity."""
    return TransitionStats(obs=identity_stats(n, dtype), delta=identity_stats(n, dtype))


def fit_stats(
    data: jax.Array,
    *,
    weights: jax.Array | None = None,
    std_floor: float = DEFAULT_STD_FLOOR,
) -> NormStats:
    """Per-feature mean and floored standard deviation of ``data``.

    Args:
      data: ``(..., n)`` samples; every axis but the last is reduced.
      weights: optional ``(...)`` non-negative weight per sample (same leading shape
        as ``data``), e.g. a replay buffer's validity mask. ``None`` weights all
        samples equally.
      std_floor: lower bound on the returned standard deviation, in the units of
        ``data``. May be a traced scalar.

    Returns:
      ``NormStats`` with ``mean`` and ``std`` of shape ``(n,)``; ``std >= std_floor``.

    Raises:
      ValueError: if ``data`` has no feature axis or ``weights`` has the wrong shape.
    """
    data = jnp.asarray(data)
    if data.ndim < 1:
        raise ValueError(f"data must have shape (..., n), got a scalar of shape {data.shape}")
    flat = data.reshape(-1, data.shape[-1])
    if weights is None:
        w = jnp.ones((flat.shape[0],), flat.dtype)
    else:
        weights = jnp.asarray(weights)
        if weights.shape != data.shape[:-1]:
            raise ValueError(
                f"weights must have the leading shape of data {data.shape[:-1]}, got {weights.shape}"
            )
        w = weights.reshape(-1).astype(flat.dtype)
    total = jnp.maximum(jnp.sum(w), jnp.finfo(flat.dtype).tiny)
    mean = jnp.sum(w[:, None] * flat, axis=0) / total
    var = jnp.sum(w[:, None] * (flat - mean) ** 2, axis=0) / total
    std = jnp.maximum(jnp.sqrt(var), std_floor)
    return NormStats(mean=mean, std=std.astype(flat.dtype))


def fit_transition_stats(
    obs: jax.Array,
    next_obs: jax.Array,
    *,
    weights: jax.Array | None = None,
    std_floor: float = DEFAULT_STD_FLOOR,
) -> TransitionStats:
    """Statistics of observations and of their one-step changes.

    Args:
      obs: ``(..., n)`` observations ``x``.
      next_obs: ``(..., n)`` the observations ``x'`` that followed them.
      weights: optional ``(...)`` per-transition weights, see :func:`fit_stats`.
      std_floor: floor on both standard deviations.

    Returns:
      ``TransitionStats(obs=fit_stats(obs), delta=fit_stats(next_obs - obs))``.
    """
    obs = jnp.asarray(obs)
    next_obs = jnp.asarray(next_obs)
    if obs.shape != next_obs.shape:
        raise ValueError(f"obs {obs.shape} and next_obs {next_obs.shape} must have the same shape")
    return TransitionStats(
        obs=fit_stats(obs, weights=weights, std_floor=std_floor),
        delta=fit_stats(next_obs - obs, weights=weights, std_floor=std_floor),
    )


def normalize(stats: NormStats, x: jax.Array) -> jax.Array:
    """``(x - mean) / std``, broadcast over leading axes.

    Args:
      stats: statistics with ``(n,)`` arrays.
      x: ``(..., n)`` raw values.

    Returns:
      ``(..., n)`` normalised values.
    """
    return (x - stats.mean) / stats.std


def denormalize(stats: NormStats, z: jax.Array) -> jax.Array:
    """Inverse of :func:`normalize`: ``z * std + mean``.

    Args:
      stats: statistics with ``(n,)`` arrays.
      z: ``(..., n)`` normalised values.

    Returns:
      ``(..., n)`` raw values.
    """
    return z * stats.std + stats.mean
