"""The imitator's learned dynamics model ``T^I_Theta`` (paper, Algorithm 1).

Notation: ``n`` observation size, ``m`` action size; ``...`` any batch axes.

The model predicts the change of observation in normalised coordinates::

    z      = (x - mean_x) / std_x                       # normalised observation
    x_next = x + mean_dx + std_dx * net([z, u])         # net: MLP, 4 x 200 ReLU

so that a network output of zero means "the average change seen in the data".
It is trained with :func:`ganmpc_jax.losses.dynamics_loss`, an MSE on
``(x' - x - mean_dx) / std_dx``.

Choices the paper leaves open, and why:
  * **Predict the change, normalised** (the paper only writes ``s' ~ T(s, a)``):
    one control step changes a DM Control observation little, so ``x + delta``
    with a normalised delta gives a well-scaled regression target and a model that
    is the identity plus a small correction. The authors' code does the same.
  * **Actions are not normalised**: DM Control actions lie in ``[-1, 1]`` already.
    They are not clipped either; iLQR's box constraints keep them in range and a
    clip would zero the derivative iLQR needs outside it.
  * **Statistics are constants** (:class:`ganmpc_jax.normalize.TransitionStats`,
    fitted once on the demonstrator transitions): ``apply`` stops their gradient,
    so a loss's gradient with respect to ``params.stats`` is exactly zero and Adam
    leaves them where they are. Refitting them mid-training would change the
    function the network has learned.
  * **An ensemble, optionally** (``DynamicsConfig.ensemble``; the paper has one model):
    ``E`` networks from ``E`` initial keys, each fitted to the same batches with its own loss,
    and the model's prediction is the mean of their normalised deltas. ``E = 1`` (the default)
    is the single network, with the parameters' structure of before (no member axis).
  * **Activation**: ReLU as in the paper (``DynamicsConfig.activation``); ReLU's
    second derivative is zero, so the dynamics contribute no curvature to iLQR
    (it is Gauss-Newton iLQR in any case) -- ``"swish"`` or ``"tanh"`` make the
    model twice continuously differentiable if that is wanted.

Example::

    model = make_dynamics(DynamicsConfig(obs_dim=3, action_dim=1))
    params = model.init(key, fit_transition_stats(obs, next_obs))
    x1 = model.apply(params, x0, u0)               # (3,), or batched (B, 3)
    x1 = model.dynamics(x0, u0, 0, params)         # iLQR callback convention
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from ganmpc_jax.models.mlp import MLP, check_activation, check_dim, check_hidden
from ganmpc_jax.normalize import (
    TransitionStats,
    denormalize,
    identity_transition_stats,
    normalize,
)

__all__ = ["DynamicsConfig", "DynamicsModel", "DynamicsParams", "make_dynamics"]


@dataclasses.dataclass(frozen=True)
class DynamicsConfig:
    """Static sizes of the dynamics model.

    Attributes:
      obs_dim: ``n``, size of an observation.
      action_dim: ``m``, size of an action.
      hidden: hidden-layer widths; the paper's table says 4 layers of 200.
      activation: hidden activation, ``"relu"`` (paper) | ``"swish"`` | ``"tanh"``
        | ``"elu"`` | ``"softplus"``.
      ensemble: ``E``, how many networks predict together (their mean); 1 (the paper's, the
        default) is one network. ``E > 1`` stacks the members' variables on a leading axis.
    """

    obs_dim: int
    action_dim: int
    hidden: tuple[int, ...] = (200, 200, 200, 200)
    activation: str = "relu"
    ensemble: int = 1

    def __post_init__(self) -> None:
        check_dim(self.obs_dim, "DynamicsConfig.obs_dim")
        check_dim(self.action_dim, "DynamicsConfig.action_dim")
        check_dim(self.ensemble, "DynamicsConfig.ensemble")
        check_hidden(self.hidden, "DynamicsConfig.hidden")
        check_activation(self.activation, "DynamicsConfig.activation")


class DynamicsParams(NamedTuple):
    """Parameters of the dynamics model.

    Attributes:
      net: the MLP's Flax variables (``{"params": ...}``); the only learned part.
      stats: normaliser statistics of observations and deltas (constants).
    """

    net: Any
    stats: TransitionStats


class DynamicsModel(NamedTuple):
    """Pure functions of the dynamics model.

    Attributes:
      config: the static sizes it was made with.
      init: ``init(key, stats=None) -> DynamicsParams``; ``None`` stats are the
        identity (mean 0, std 1).
      apply: ``apply(params, obs (..., n), action (..., m)) -> next_obs (..., n)``;
        ``obs`` and ``action`` must have the same leading axes.
      dynamics: ``dynamics(x (n,), u (m,), t, params) -> (n,)``, the iLQR callback;
        ``t`` is ignored (the model is time-invariant).
      normalized_delta: ``normalized_delta(params, obs, action) -> (..., n)``, the
        raw network output, i.e. the predicted ``(x' - x - mean_dx) / std_dx`` (an
        ensemble's: the members' mean).
      member_deltas: ``member_deltas(params, obs, action) -> (E, ..., n)``, each member's
        ``normalized_delta`` (``E = 1``: the one network's, with a leading axis of 1).
    """

    config: DynamicsConfig
    init: Callable[..., DynamicsParams]
    apply: Callable[[DynamicsParams, jax.Array, jax.Array], jax.Array]
    dynamics: Callable[[jax.Array, jax.Array, jax.Array, DynamicsParams], jax.Array]
    normalized_delta: Callable[[DynamicsParams, jax.Array, jax.Array], jax.Array]
    member_deltas: Callable[[DynamicsParams, jax.Array, jax.Array], jax.Array]


def make_dynamics(config: DynamicsConfig) -> DynamicsModel:
    """Builds the dynamics model's pure ``init``/``apply`` functions.

    Args:
      config: static sizes.

    Returns:
      A :class:`DynamicsModel`.
    """
    net = MLP(hidden=config.hidden, out=config.obs_dim, activation=config.activation)
    n, m, E = config.obs_dim, config.action_dim, config.ensemble

    def init(key: jax.Array, stats: TransitionStats | None = None) -> DynamicsParams:
        """Glorot-uniform weights (an ensemble: member ``e`` from ``split(key, E)[e]``);
        ``stats`` defaults to the identity."""
        if stats is None:
            stats = identity_transition_stats(n)
        x0 = jnp.zeros((n + m,), jnp.float32)
        if E == 1:
            variables = net.init(key, x0)
        else:
            variables = jax.vmap(lambda k: net.init(k, x0))(jax.random.split(key, E))
        return DynamicsParams(net=variables, stats=stats)

    def member_deltas(params: DynamicsParams, obs: jax.Array, action: jax.Array) -> jax.Array:
        stats = jax.lax.stop_gradient(params.stats)
        z = jnp.concatenate([normalize(stats.obs, obs), action], axis=-1)
        if E == 1:
            return net.apply(params.net, z)[None]
        return jax.vmap(lambda v: net.apply(v, z))(params.net)

    def normalized_delta(params: DynamicsParams, obs: jax.Array, action: jax.Array) -> jax.Array:
        deltas = member_deltas(params, obs, action)
        return deltas[0] if E == 1 else jnp.mean(deltas, axis=0)

    def apply(params: DynamicsParams, obs: jax.Array, action: jax.Array) -> jax.Array:
        stats = jax.lax.stop_gradient(params.stats)
        return obs + denormalize(stats.delta, normalized_delta(params, obs, action))

    def dynamics(x: jax.Array, u: jax.Array, t: jax.Array, params: DynamicsParams) -> jax.Array:
        del t
        return apply(params, x, u)

    return DynamicsModel(
        config=config,
        init=init,
        apply=apply,
        dynamics=dynamics,
        normalized_delta=normalized_delta,
        member_deltas=member_deltas,
    )
