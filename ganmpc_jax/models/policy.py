"""The behaviour-cloning policy ``pi^BC_chi`` (paper, Algorithm 1, step 3).

Notation: ``n`` observation size, ``m`` action size; ``...`` any batch axes.

``a = tanh(net((x - mean_x) / std_x))``, trained by
:func:`ganmpc_jax.losses.bc_loss` on the demonstrator's (state, action) pairs. It is
iLQR's initial control guess (rolled through the learned dynamics over the
horizon) and, on its own, the BC baseline.

Choices the paper leaves open, and why:
  * **Size**: the paper gives no size for the BC network; we use the dynamics
    model's 4 x 200 ReLU MLP, the only size the paper gives for a network of the
    state.
  * **Output in [-1, 1] by tanh**: DM Control's action bounds for all three tasks;
    the demonstrator's (SAC) actions lie in the same box.
  * **Input normalised** with constant statistics of the demonstrator's
    observations (``apply`` stops their gradient, as in the dynamics model).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from ganmpc_jax.models.mlp import MLP, check_activation, check_dim, check_hidden
from ganmpc_jax.normalize import NormStats, identity_stats, normalize

__all__ = ["PolicyConfig", "PolicyModel", "PolicyParams", "make_policy"]


@dataclasses.dataclass(frozen=True)
class PolicyConfig:
    """Static sizes of the BC policy.

    Attributes:
      obs_dim: ``n``.
      action_dim: ``m``.
      hidden: hidden-layer widths (the paper gives none; 4 x 200 as the dynamics).
      activation: hidden activation, see :data:`ganmpc_jax.models.mlp.ACTIVATIONS`.
    """

    obs_dim: int
    action_dim: int
    hidden: tuple[int, ...] = (200, 200, 200, 200)
    activation: str = "relu"

    def __post_init__(self) -> None:
        check_dim(self.obs_dim, "PolicyConfig.obs_dim")
        check_dim(self.action_dim, "PolicyConfig.action_dim")
        check_hidden(self.hidden, "PolicyConfig.hidden")
        check_activation(self.activation, "PolicyConfig.activation")


class PolicyParams(NamedTuple):
    """Parameters of the BC policy.

    Attributes:
      net: the MLP's Flax variables; the only learned part.
      obs_stats: normaliser statistics of observations (constants).
    """

    net: Any
    obs_stats: NormStats


class PolicyModel(NamedTuple):
    """Pure functions of the BC policy.

    Attributes:
      config: the static sizes it was made with.
      init: ``init(key, obs_stats=None) -> PolicyParams``.
      apply: ``apply(params, obs (..., n)) -> action (..., m)`` in ``[-1, 1]``.
    """

    config: PolicyConfig
    init: Callable[..., PolicyParams]
    apply: Callable[[PolicyParams, jax.Array], jax.Array]


def make_policy(config: PolicyConfig) -> PolicyModel:
    """Builds the BC policy's pure ``init``/``apply`` functions.

    Args:
      config: static sizes.

    Returns:
      A :class:`PolicyModel`.
    """
    net = MLP(hidden=config.hidden, out=config.action_dim, activation=config.activation)

    def init(key: jax.Array, obs_stats: NormStats | None = None) -> PolicyParams:
        """Glorot-uniform weights; ``obs_stats`` defaults to the identity."""
        if obs_stats is None:
            obs_stats = identity_stats(config.obs_dim)
        variables = net.init(key, jnp.zeros((config.obs_dim,), jnp.float32))
        return PolicyParams(net=variables, obs_stats=obs_stats)

    def apply(params: PolicyParams, obs: jax.Array) -> jax.Array:
        stats = jax.lax.stop_gradient(params.obs_stats)
        return jnp.tanh(net.apply(params.net, normalize(stats, obs)))

    return PolicyModel(config=config, init=init, apply=apply)
