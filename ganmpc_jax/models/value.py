"""The demonstrator-occupancy value: an engineered terminal cost read from the demonstrations' states.

Ours, beyond the paper (``TrainConfig.terminal_value``, off by default). The MPC plans 10 steps; a
pendulum three times heavier needs more swings than that to rise, and the ``flow`` stage cost
asks each step only for the demonstrator's next step, so nothing in the plan says which states
lead on. This value does: it is high where the demonstrator, from that state, soon spends its time
where it spends most of it. With ``z(.)`` the demonstrator's normalised coordinates::

    rho(s)   = mean_j exp(-|z(s) - z(s_j)|^2 / (2 bandwidth^2)) / max rho     kernel density, in [0, 1]
    G_t      = rho(s_t) + discount * G_{t+1},   G_L = rho(s_L) / (1 - discount)   along each demonstration
    V(s)     ~ (1 - discount) * G                                            an MLP regressed on (s_t, G_t)
    terminal = terminal_value * (1 - V(x_H))                                 added to the MPC cost at t = H

It reads no reward: only the demonstrator's states, as ``N_Psi`` does. The reference states
``s_j`` are ``refs`` of the demonstrations' states drawn at random; the tail past a
demonstration's last state is taken as staying there (``G_L``). Measured first with the true
physics (``bin/oracle_mpc.py --variants oracle-density``) and then trained (BENCHMARKS.md).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp

from ganmpc_jax.models.mlp import MLP, check_dim, check_hidden
from ganmpc_jax.normalize import NormStats, normalize

__all__ = ["ValueConfig", "ValueModel", "ValueParams", "make_value"]


@dataclasses.dataclass(frozen=True)
class ValueConfig:
    """Static settings of the occupancy value.

    Attributes:
      obs_dim: ``n``.
      hidden: MLP widths (tanh, so that iLQR's exact Hessian of the terminal cost is not zero).
      discount: per-step discount of the occupancy-to-go, in ``(0, 1)``.
      bandwidth: the kernel's width in normalised units, ``> 0``.
      refs: reference states of the density.
    """

    obs_dim: int
    hidden: tuple[int, ...] = (128, 128)
    discount: float = 0.99
    bandwidth: float = 0.3
    refs: int = 2048

    def __post_init__(self) -> None:
        check_dim(self.obs_dim, "ValueConfig.obs_dim")
        check_hidden(self.hidden, "ValueConfig.hidden")
        check_dim(self.refs, "ValueConfig.refs")
        if not 0.0 < self.discount < 1.0:
            raise ValueError(f"ValueConfig.discount must lie in (0, 1), got {self.discount!r}")
        if not self.bandwidth > 0.0:
            raise ValueError(f"ValueConfig.bandwidth must be > 0, got {self.bandwidth!r}")


class ValueParams(NamedTuple):
    """``net``: the MLP's Flax variables; ``stats``: the demonstrator's observation statistics."""

    net: Any
    stats: NormStats


class ValueModel(NamedTuple):
    """Pure functions of the occupancy value.

    Attributes:
      config: the static settings.
      init: ``init(key, stats) -> ValueParams``.
      apply: ``apply(params, obs (n,)) -> ()``, the value (about ``[0, 1]``).
      targets: ``targets(key, obs (N, T, n), stats) -> (N, T)``, the regression targets
        ``(1 - discount) G_t`` of the demonstrations' states.
    """

    config: ValueConfig
    init: Callable[[jax.Array, NormStats], ValueParams]
    apply: Callable[[ValueParams, jax.Array], jax.Array]
    targets: Callable[[jax.Array, jax.Array, NormStats], jax.Array]


def make_value(config: ValueConfig) -> ValueModel:
    n = config.obs_dim
    net = MLP(hidden=config.hidden, out=1, activation="tanh")

    def init(key: jax.Array, stats: NormStats) -> ValueParams:
        return ValueParams(net.init(key, jnp.zeros((n,), jnp.float32)), stats)

    def apply(params: ValueParams, obs: jax.Array) -> jax.Array:
        return net.apply(params.net, normalize(jax.lax.stop_gradient(params.stats), obs))[0]

    def targets(key: jax.Array, obs: jax.Array, stats: NormStats) -> jax.Array:
        if obs.ndim != 3 or obs.shape[-1] != n:
            raise ValueError(f"value targets need demonstrations (N, T, {n}), got {obs.shape}")
        num, length = obs.shape[:2]
        z = normalize(stats, obs.reshape(-1, n))
        refs = z[jax.random.choice(key, z.shape[0], (min(config.refs, z.shape[0]),), replace=False)]

        def density(chunk):  # (c, n) -> (c,), in pieces so that (states x refs) stays small
            d2 = jnp.sum((chunk[:, None, :] - refs[None]) ** 2, axis=-1)
            return jnp.mean(jnp.exp(-d2 / (2.0 * config.bandwidth**2)), axis=1)

        size = 512
        pad = (-z.shape[0]) % size
        zp = jnp.concatenate([z, jnp.repeat(z[-1:], pad, axis=0)]) if pad else z
        rho = jax.lax.map(density, zp.reshape(-1, size, n)).reshape(-1)[: z.shape[0]]
        rho = (rho / jnp.max(rho)).reshape(num, length)
        g = config.discount

        def back(acc, r):
            acc = r + g * acc
            return acc, acc

        last = rho[:, -1] / (1.0 - g)
        _, togo = jax.lax.scan(back, last, rho[:, :-1].T, reverse=True)  # (T-1, N)
        return (1.0 - g) * jnp.concatenate([togo.T, last[:, None]], axis=1)

    return ValueModel(config=config, init=init, apply=apply, targets=targets)
