"""GAN-MPC's learned models as pure ``init``/``apply`` functions.

Each ``make_*(config)`` takes a frozen dataclass of static sizes and returns a
NamedTuple of pure functions; parameters are plain pytrees (NamedTuples of Flax
variable dicts and normaliser statistics), so nothing stateful crosses ``jit``.

  make_dynamics       the imitator's dynamics model ``T^I`` (also an iLQR callback)
  make_policy         the behaviour-cloning policy ``pi^BC`` (iLQR's initial guess)
  make_next_state     the demonstrator's next-state predictor ``N_Psi`` (the target)
  make_cost           the MPC cost: engineered distance + learned terminal cost
                      (``without_learned_term``: the same cost with the learned term removed)
  make_discriminator  the LSTM discriminator over state trajectories
  make_value          the demonstrator-occupancy value (an optional engineered terminal cost; ours)
"""

from ganmpc_jax.models.cost import (
    CostConfig,
    CostModel,
    CostParams,
    CostTerms,
    LearnedCostParams,
    bind_cost_params,
    make_cost,
    without_learned_term,
)
from ganmpc_jax.models.discriminator import (
    DiscriminatorConfig,
    DiscriminatorModel,
    DiscriminatorParams,
    make_discriminator,
)
from ganmpc_jax.models.dynamics import DynamicsConfig, DynamicsModel, DynamicsParams, make_dynamics
from ganmpc_jax.models.mlp import ACTIVATIONS
from ganmpc_jax.models.next_state import (
    NextStateConfig,
    NextStateModel,
    NextStateParams,
    make_next_state,
)
from ganmpc_jax.models.policy import PolicyConfig, PolicyModel, PolicyParams, make_policy
from ganmpc_jax.models.value import ValueConfig, ValueModel, ValueParams, make_value

__all__ = [
    "ACTIVATIONS",
    "CostConfig",
    "CostModel",
    "CostParams",
    "CostTerms",
    "DiscriminatorConfig",
    "DiscriminatorModel",
    "DiscriminatorParams",
    "DynamicsConfig",
    "DynamicsModel",
    "DynamicsParams",
    "LearnedCostParams",
    "NextStateConfig",
    "NextStateModel",
    "NextStateParams",
    "PolicyConfig",
    "PolicyModel",
    "PolicyParams",
    "ValueConfig",
    "ValueModel",
    "ValueParams",
    "bind_cost_params",
    "make_cost",
    "make_discriminator",
    "make_dynamics",
    "make_next_state",
    "make_policy",
    "make_value",
    "without_learned_term",
]
