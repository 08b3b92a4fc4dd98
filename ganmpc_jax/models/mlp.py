"""The multilayer perceptron every model here is built from, and its activations.

The paper (Algorithm 1, step 1) initialises every network "from a Glorot-Uniform
distribution"; all kernels here use ``glorot_uniform`` and biases start at zero
(the paper does not say; zero is the usual choice). "4 layers, 200 hidden neurons"
in the hyperparameter table is read as four hidden layers of 200 followed by a
linear output layer.

The paper uses ReLU. ReLU has a zero second derivative almost everywhere, so the
Hessians iLQR takes of a ReLU model come only from the cost's own curvature; the
activation is therefore a setting (``"relu"`` | ``"swish"`` | ``"tanh"`` |
``"elu"`` | ``"softplus"``) so that a smooth alternative can be tried.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import flax.linen as nn
import jax
import jax.numpy as jnp

__all__ = ["ACTIVATIONS", "MLP", "check_activation", "check_dim", "check_hidden"]

ACTIVATIONS: dict[str, Callable[[jax.Array], jax.Array]] = {
    "relu": nn.relu,
    "swish": nn.swish,
    "tanh": jnp.tanh,
    "elu": nn.elu,
    "softplus": nn.softplus,
}

glorot_uniform = nn.initializers.glorot_uniform()


def check_activation(name: str, what: str = "activation") -> None:
    """Raise one clear ``ValueError`` if ``name`` is not a known activation."""
    if name not in ACTIVATIONS:
        raise ValueError(f"{what} must be one of {sorted(ACTIVATIONS)}, got {name!r}")


def check_dim(value: int, what: str) -> None:
    """Raise one clear ``ValueError`` unless ``value`` is a positive int."""
    if not isinstance(value, int) or isinstance(value, bool) or value <= 0:
        raise ValueError(f"{what} must be a positive int, got {value!r}")


def check_hidden(hidden: Sequence[int], what: str = "hidden") -> None:
    """Raise one clear ``ValueError`` unless ``hidden`` is a tuple of positive ints."""
    if not isinstance(hidden, tuple) or not all(
        isinstance(h, int) and not isinstance(h, bool) and h > 0 for h in hidden
    ):
        raise ValueError(f"{what} must be a tuple of positive ints, got {hidden!r}")


class MLP(nn.Module):
    """Dense layers with an activation between them and a linear output.

    Attributes:
      hidden: widths of the hidden layers.
      out: width of the output layer.
      activation: a key of :data:`ACTIVATIONS`.
      out_scale: the output layer's Glorot-uniform kernel scaled by this factor (1 = plain
        Glorot); a small value starts the network's output near zero without zeroing its
        gradients.
    """

    hidden: tuple[int, ...]
    out: int
    activation: str = "relu"
    out_scale: float = 1.0

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        """Maps ``(..., d_in)`` to ``(..., out)``."""
        act = ACTIVATIONS[self.activation]
        for i, width in enumerate(self.hidden):
            x = act(nn.Dense(width, kernel_init=glorot_uniform, name=f"hidden_{i}")(x))
        out_init = glorot_uniform if self.out_scale == 1.0 else nn.initializers.variance_scaling(
            self.out_scale**2, "fan_avg", "uniform")
        return nn.Dense(self.out, kernel_init=out_init, name="out")(x)
