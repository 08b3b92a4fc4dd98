"""The LSTM discriminator ``Q(tau_s | Phi^disc)`` over state trajectories.

Notation: ``B`` trajectories of ``P`` states of size ``n``.

``logits = head(h_P)`` where ``h_P`` is the last hidden state of an LSTM run over
``M ((s_0 .. s_{P-1}) - mean_x) / std_x``; ``Q = sigmoid(logits)`` is the
probability that a trajectory is the demonstrator's. Losses take the logits
(:func:`ganmpc_jax.losses.discriminator_loss`, :func:`ganmpc_jax.losses.generator_loss`).

Choices the paper leaves open, and why:
  * **Inputs normalised** with the demonstrator's observation statistics, so that
    every feature enters at a comparable scale (constants; ``apply`` stops their
    gradient).
  * **State mask** ``M = diag(mask)`` (the paper's cheetah partial observability:
    positions kept, velocities masked except ``rootx``'s): masked features are
    multiplied by 0 after normalisation, so they have no influence at all -- the
    gradient of the logits with respect to them is exactly zero, for the generator
    and for the R1 penalty alike. The mask is stored in the parameters as a
    constant (gradient stopped) so it can differ per vmapped run.
  * **Size**: one LSTM layer of 64 units and a linear head (the paper gives no
    size). The final hidden state is read out, because the question is about the
    whole trajectory.
  * **Initialisation**: Glorot-uniform for every kernel, recurrent ones included,
    as Algorithm 1 says for all networks; zero biases.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

import flax.linen as nn
import jax
import jax.numpy as jnp

from ganmpc_jax.models.mlp import MLP, check_activation, check_dim, check_hidden, glorot_uniform
from ganmpc_jax.normalize import NormStats, identity_stats, normalize

__all__ = [
    "DiscriminatorConfig",
    "DiscriminatorModel",
    "DiscriminatorParams",
    "make_discriminator",
]


@dataclasses.dataclass(frozen=True)
class DiscriminatorConfig:
    """Static sizes of the discriminator.

    Attributes:
      obs_dim: ``n``.
      lstm_size: LSTM hidden units.
      head_hidden: hidden widths of the MLP head after the LSTM (``()``: linear).
      head_activation: activation of that head.
    """

    obs_dim: int
    lstm_size: int = 64
    head_hidden: tuple[int, ...] = ()
    head_activation: str = "relu"

    def __post_init__(self) -> None:
        check_dim(self.obs_dim, "DiscriminatorConfig.obs_dim")
        check_dim(self.lstm_size, "DiscriminatorConfig.lstm_size")
        check_hidden(self.head_hidden, "DiscriminatorConfig.head_hidden")
        check_activation(self.head_activation, "DiscriminatorConfig.head_activation")


class DiscriminatorParams(NamedTuple):
    """Parameters of the discriminator.

    Attributes:
      net: the LSTM's and head's Flax variables; the only learned part.
      stats: observation statistics (constants).
      mask: ``(n,)`` 1 for compared variables, 0 for masked ones (constant).
    """

    net: Any
    stats: NormStats
    mask: jax.Array


class DiscriminatorModel(NamedTuple):
    """Pure functions of the discriminator.

    Attributes:
      config: the static sizes it was made with.
      init: ``init(key, stats=None, mask=None) -> DiscriminatorParams``.
      apply: ``apply(params, states (..., P, n)) -> logits (...)``; ``(B, P, n)`` gives ``(B,)``.
    """

    config: DiscriminatorConfig
    init: Callable[..., DiscriminatorParams]
    apply: Callable[[DiscriminatorParams, jax.Array], jax.Array]


class _LSTMClassifier(nn.Module):
    lstm_size: int
    head_hidden: tuple[int, ...]
    head_activation: str

    @nn.compact
    def __call__(self, seq: jax.Array) -> jax.Array:
        cell = nn.LSTMCell(
            self.lstm_size,
            kernel_init=glorot_uniform,
            recurrent_kernel_init=glorot_uniform,
        )
        (_, h_last), _ = nn.RNN(cell, return_carry=True, name="lstm")(seq)
        logit = MLP(hidden=self.head_hidden, out=1, activation=self.head_activation, name="head")(h_last)
        return logit[..., 0]


def make_discriminator(config: DiscriminatorConfig) -> DiscriminatorModel:
    """Builds the discriminator's pure ``init``/``apply`` functions.

    Args:
      config: static sizes.

    Returns:
      A :class:`DiscriminatorModel`.
    """
    n = config.obs_dim
    net = _LSTMClassifier(config.lstm_size, config.head_hidden, config.head_activation)

    def init(
        key: jax.Array,
        stats: NormStats | None = None,
        mask: jax.Array | None = None,
    ) -> DiscriminatorParams:
        """Glorot-uniform weights; identity ``stats`` and an all-ones ``mask`` by default."""
        if stats is None:
            stats = identity_stats(n)
        mask = jnp.ones((n,), jnp.float32) if mask is None else jnp.asarray(mask, jnp.float32)
        if mask.shape != (n,):
            raise ValueError(f"mask must have shape ({n},), got {mask.shape}")
        variables = net.init(key, jnp.zeros((1, 2, n), jnp.float32))
        return DiscriminatorParams(net=variables, stats=stats, mask=mask)

    def apply(params: DiscriminatorParams, states: jax.Array) -> jax.Array:
        if states.ndim < 2 or states.shape[-1] != n:
            raise ValueError(f"states must have shape (..., P, {n}), got {states.shape}")
        stats, mask = jax.lax.stop_gradient((params.stats, params.mask))
        seq = mask * normalize(stats, states)
        batch_shape = seq.shape[:-2]
        seq = seq.reshape((-1,) + seq.shape[-2:])
        return net.apply(params.net, seq).reshape(batch_shape)

    return DiscriminatorModel(config=config, init=init, apply=apply)
