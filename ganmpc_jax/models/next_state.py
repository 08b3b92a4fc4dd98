"""The demonstrator's next-state predictor ``N_Psi`` (paper, Algorithm 1, step 4).

Notation: ``n`` observation size; ``L`` a number of predicted steps; ``...`` any
batch axes.

``N_Psi(x) = x + mean_dx + std_dx * net((x - mean_x) / std_x)``: where the
demonstrator would be one step after ``x``. Its prediction is the MPC cost's
target state (:mod:`ganmpc_jax.models.cost`). Trained by
:func:`ganmpc_jax.losses.next_state_loss` in normalised-delta space.

Choices the paper leaves open, and why:
  * **An MLP of the current state, not an LSTM of the history.** The paper defines
    ``N_Psi: S^D -> S^D`` and trains it on pairs ``(s, s')``; that is what we build.
    The authors' code uses an LSTM over the past states. An MLP needs no history
    carry inside the MPC policy (so ``act(carry, obs)`` stays cheap and the
    receding-horizon loop carries nothing extra), and DM Control observations of
    these tasks are Markov: position and velocity determine the next state.
  * **Same form and size as the dynamics model** (4 x 200 ReLU MLP, normalised
    delta): it is a dynamics model of the demonstrator under its own policy.
  * **Several steps ahead** by feeding the prediction back
    (:attr:`NextStateModel.predict_horizon`), when a cost wants a target per stage.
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

__all__ = ["NextStateConfig", "NextStateModel", "NextStateParams", "make_next_state"]


@dataclasses.dataclass(frozen=True)
class NextStateConfig:
    """Static sizes of ``N_Psi``.

    Attributes:
      obs_dim: ``n``.
      hidden: hidden-layer widths (the paper gives none; 4 x 200 as the dynamics).
      activation: hidden activation, see :data:`ganmpc_jax.models.mlp.ACTIVATIONS`.
    """

    obs_dim: int
    hidden: tuple[int, ...] = (200, 200, 200, 200)
    activation: str = "relu"

    def __post_init__(self) -> None:
        check_dim(self.obs_dim, "NextStateConfig.obs_dim")
        check_hidden(self.hidden, "NextStateConfig.hidden")
        check_activation(self.activation, "NextStateConfig.activation")


class NextStateParams(NamedTuple):
    """Parameters of ``N_Psi``.

    Attributes:
      net: the MLP's Flax variables; the only learned part.
      stats: statistics of the demonstrator's observations and one-step changes
        (constants).
    """

    net: Any
    stats: TransitionStats


class NextStateModel(NamedTuple):
    """Pure functions of ``N_Psi``.

    Attributes:
      config: the static sizes it was made with.
      init: ``init(key, stats=None) -> NextStateParams``.
      apply: ``apply(params, obs (..., n)) -> predicted next obs (..., n)``.
      normalized_delta: ``normalized_delta(params, obs) -> (..., n)``, the raw
        network output, i.e. the predicted ``(x' - x - mean_dx) / std_dx``.
      predict_horizon: ``predict_horizon(params, obs (..., n), length) -> (..., L, n)``,
        the predictions ``N(x), N(N(x)), ...`` (``length`` is a static int).
    """

    config: NextStateConfig
    init: Callable[..., NextStateParams]
    apply: Callable[[NextStateParams, jax.Array], jax.Array]
    normalized_delta: Callable[[NextStateParams, jax.Array], jax.Array]
    predict_horizon: Callable[[NextStateParams, jax.Array, int], jax.Array]


def make_next_state(config: NextStateConfig) -> NextStateModel:
    """Builds ``N_Psi``'s pure ``init``/``apply`` functions.

    Args:
      config: static sizes.

    Returns:
      A :class:`NextStateModel`.
    """
    n = config.obs_dim
    net = MLP(hidden=config.hidden, out=n, activation=config.activation)

    def init(key: jax.Array, stats: TransitionStats | None = None) -> NextStateParams:
        """Glorot-uniform weights; ``stats`` defaults to the identity."""
        if stats is None:
            stats = identity_transition_stats(n)
        return NextStateParams(net=net.init(key, jnp.zeros((n,), jnp.float32)), stats=stats)

    def normalized_delta(params: NextStateParams, obs: jax.Array) -> jax.Array:
        stats = jax.lax.stop_gradient(params.stats)
        return net.apply(params.net, normalize(stats.obs, obs))

    def apply(params: NextStateParams, obs: jax.Array) -> jax.Array:
        stats = jax.lax.stop_gradient(params.stats)
        return obs + denormalize(stats.delta, normalized_delta(params, obs))

    def predict_horizon(params: NextStateParams, obs: jax.Array, length: int) -> jax.Array:
        if not isinstance(length, int) or length <= 0:
            raise ValueError(f"length must be a positive (static) int, got {length!r}")

        def step(x, _):
            x_next = apply(params, x)
            return x_next, x_next

        _, xs = jax.lax.scan(step, obs, None, length=length)  # (L, ..., n)
        return jnp.moveaxis(xs, 0, -2)

    return NextStateModel(
        config=config,
        init=init,
        apply=apply,
        normalized_delta=normalized_delta,
        predict_horizon=predict_horizon,
    )
