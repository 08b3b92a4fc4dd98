"""A batched, differentiable, control-limited iLQR, and receding-horizon control built on it.

Imports only jax and numpy. See `ganmpc_jax.mpc.ilqr` for the notation and the algorithm.

    from ganmpc_jax import mpc
    res = mpc.ilqr(cost, dynamics, x0, us_init, cost_params, dynamics_params,
                   num_iterations=10, u_min=-1.0, u_max=1.0)
"""

from ganmpc_jax.mpc.boxqp import BoxQPSolution, box_qp
from ganmpc_jax.mpc.ilqr import ILQRResult, ilqr, rollout, trajectory_cost
from ganmpc_jax.mpc.receding import EpisodeStep, MPCStep, mpc_step, receding_horizon, shift

__all__ = [
    "BoxQPSolution",
    "EpisodeStep",
    "ILQRResult",
    "MPCStep",
    "box_qp",
    "ilqr",
    "mpc_step",
    "receding_horizon",
    "rollout",
    "shift",
    "trajectory_cost",
]
