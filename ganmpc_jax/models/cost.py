"""The parameterised MPC cost: an engineered part plus a learned terminal cost.

Notation (the iLQR callback convention of :mod:`ganmpc_jax.mpc`): a plan has
states ``x: (T+1, n)`` and controls ``u: (T, m)``; the cost is called per time
step as ``cost(x_t (n,), u_t (m,), t, cost_params) -> ()`` for stages
``t = 0..T-1`` and once more at ``t = T`` (terminal, with ``u = 0``). ``T`` is the
MPC horizon ``H`` and is static (``CostConfig.horizon``).

With ``z(.) = (. - mean_x) / std_x`` (the demonstrator's observation statistics),
``g_t`` the target state, ``M = diag(mask)``, ``alpha = sigmoid(alpha_logit)``::

    d_t       = || M (z(x_t) - z(g_t)) ||^2                         engineered distance
    learned   = || f_phi([z(x_T), M z(g_T)]) ||^2                   learned terminal cost
    stage     = (1 - alpha) * state_weight * d_t + action_weight * ||u_t - r_t||^2
    terminal  = gamma * ((1 - alpha) * d_T + alpha * learned)

With ``CostConfig.stage = "flow"`` the distance compares transitions instead of states: a
``flow_fn(x, u, flow_params) -> (r (n,), g (n,))`` given to :func:`make_cost` returns the residual
``r`` between the imitator's predicted next state and the demonstrator's (in units of the
demonstrator's per-step change) and the demonstrator's next state ``g``; then ``d_t = ||M r||^2``
for stages, ``d_T = 0``, and the learned term's target input is ``z(g)`` at ``x_T``.

``f_phi`` is an MLP with 4 hidden layers of 128 (ReLU), the paper's "cost model
network"; ``gamma`` is the paper's terminal cost weight (1 in its table). Stage
and terminal are chosen with ``jnp.where(t == T, ...)``: both are evaluated, which
costs one small MLP per stage but keeps the function branch-free under ``vmap``
and differentiable everywhere.

The pytree :class:`CostParams` holds everything the cost reads, so a batch of MPC
problems can have one target each (``vmap`` with ``in_axes`` ``0`` on
``target`` and ``None`` elsewhere). Only ``CostParams.learned`` (``phi`` and
``alpha_logit``) is meant to be trained -- differentiate with respect to the whole
``CostParams`` and keep ``grads.learned``. ``stats`` are constants: the cost stops
their gradient. ``target``, ``mask``, ``gamma``, ``state_weight`` and
``action_weight`` are ordinary traced inputs (so they can be swept or vmapped).

Choices the paper leaves open, and why:
  * **Target**: ``N_Psi``'s prediction, one state ``(n,)`` used at every stage and
    at the end, or one per step ``(T+1, n)`` (e.g. from
    ``NextStateModel.predict_horizon``) indexed by ``t``.
  * **Distance in normalised coordinates**: the observation's features have
    different units (cos, sin, angular velocity); normalising by the
    demonstrator's spread weighs them comparably.
  * **Learned term = squared norm of the MLP's output** (as in the authors' code):
    non-negative, and with a ReLU net its Hessian in ``x`` is ``2 J^T J``, positive
    semi-definite, which iLQR needs. Output width ``terminal_out_dim`` defaults to
    ``n``. Its inputs are the normalised state and the (masked) normalised target,
    so it can judge "how far from where the demonstrator goes next".
  * **Relative weight** ``alpha = sigmoid(alpha_logit)`` between the engineered
    distance (``1 - alpha``) and the learned cost (``alpha``); it starts at
    ``CostConfig.alpha_init`` = 0.5. The authors' code instead learns one
    sigmoid-squashed weight per engineered term.
  * **The action penalty stays outside the mixture**: it keeps iLQR's control
    Hessian positive definite whatever ``alpha`` becomes. Default weight 0.01
    (the paper gives none), in units of the squared ``[-1, 1]`` action.
  * **Mask** (partial observability, the paper's cheetah table): the masked
    variables of the target are unknown, so they are dropped from the distance
    and zeroed in the network's target input. The network still sees the
    imitator's full state: it is the imitator's cost.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from ganmpc_jax.models.mlp import MLP, check_activation, check_dim, check_hidden
from ganmpc_jax.normalize import NormStats, normalize

__all__ = [
    "CostConfig",
    "CostModel",
    "CostParams",
    "CostTerms",
    "LearnedCostParams",
    "bind_cost_params",
    "make_cost",
    "without_learned_term",
]

DEFAULT_ACTION_WEIGHT = 0.01


@dataclasses.dataclass(frozen=True)
class CostConfig:
    """Static settings of the MPC cost.

    Attributes:
      obs_dim: ``n``.
      action_dim: ``m``.
      horizon: ``T``, the number of control steps; ``t == T`` is the terminal call.
      hidden: hidden widths of the terminal-cost MLP (paper: 4 x 128).
      activation: its hidden activation (paper: ReLU).
      terminal_out_dim: output width of the terminal-cost MLP; ``None`` means ``n``.
      alpha_init: initial relative weight of the learned term, in ``(0, 1)``.
      stage: ``"track"`` (distance of states to targets) or ``"flow"`` (distance of the
        imitator's predicted transition to the demonstrator's; needs ``make_cost(flow_fn=...)``).
      out_init_scale: scale of the terminal MLP's output-layer initialisation relative to
        Glorot-uniform. The default 0.01 starts the learned term near zero (about 1e-4 of a plain
        Glorot start), so the MPC begins as the engineered tracking MPC; with 1.0 (plain Glorot,
        the paper's literal reading) a random terminal cost of the size of the engineered one
        steers the first plans (measured in BENCHMARKS.md: pendulum swing-up 0.000 relative reward
        at pole mass 3 versus 0.104 for tracking alone).
    """

    obs_dim: int
    action_dim: int
    horizon: int
    hidden: tuple[int, ...] = (128, 128, 128, 128)
    activation: str = "relu"
    terminal_out_dim: int | None = None
    alpha_init: float = 0.5
    out_init_scale: float = 0.01
    stage: str = "track"

    def __post_init__(self) -> None:
        check_dim(self.obs_dim, "CostConfig.obs_dim")
        check_dim(self.action_dim, "CostConfig.action_dim")
        check_dim(self.horizon, "CostConfig.horizon")
        check_hidden(self.hidden, "CostConfig.hidden")
        check_activation(self.activation, "CostConfig.activation")
        if self.terminal_out_dim is not None:
            check_dim(self.terminal_out_dim, "CostConfig.terminal_out_dim")
        if not 0.0 < self.alpha_init < 1.0:
            raise ValueError(f"CostConfig.alpha_init must lie in (0, 1), got {self.alpha_init!r}")
        if self.stage not in ("track", "flow"):
            raise ValueError(f"CostConfig.stage must be 'track' or 'flow', got {self.stage!r}")
        if not (isinstance(self.out_init_scale, (int, float)) and 0.0 < self.out_init_scale <= 1.0):
            raise ValueError(f"CostConfig.out_init_scale must lie in (0, 1], got {self.out_init_scale!r}")


class LearnedCostParams(NamedTuple):
    """The trainable part of the cost (the generator's ``Phi^gen``).

    Attributes:
      net: the terminal-cost MLP's Flax variables.
      alpha_logit: ``()`` logit of the learned term's relative weight.
    """

    net: Any
    alpha_logit: jax.Array


class CostParams(NamedTuple):
    """Everything the cost reads; one MPC problem's worth.

    Attributes:
      learned: trainable parameters.
      target: ``(n,)`` target state, or ``(T+1, n)`` one per time step.
      stats: demonstrator observation statistics (constants).
      mask: ``(n,)`` 1 for compared variables, 0 for unknown ones.
      gamma: ``()`` terminal cost weight (paper: 1).
      state_weight: ``()`` weight of the stage distance.
      action_weight: ``()`` weight of the action penalty.
      action_ref: ``(m,)`` or ``(T, m)`` reference ``r_t`` of the action penalty
        ``||u_t - r_t||^2``: zeros (a plain effort penalty) or the MPC's initial guess (a
        penalty on departing from the BC plan).
      flow: what ``flow_fn`` reads (``stage="flow"``; in the agent the imitator's and the
        demonstrator's dynamics and the BC policy, gradients stopped), ``None`` otherwise.
    """

    learned: LearnedCostParams
    target: jax.Array
    stats: NormStats
    mask: jax.Array
    gamma: jax.Array
    state_weight: jax.Array
    action_weight: jax.Array
    action_ref: jax.Array
    flow: Any = None


class CostTerms(NamedTuple):
    """The cost's parts at one time step (for metrics and tests); all ``()``.

    Attributes:
      distance: ``d_t``, the masked normalised squared distance to the target.
      action: ``||u_t||^2``.
      learned: ``||f_phi(...)||^2`` (evaluated at every ``t``, used at ``t == T``).
      alpha: ``sigmoid(alpha_logit)``.
      total: the cost itself.
    """

    distance: jax.Array
    action: jax.Array
    learned: jax.Array
    alpha: jax.Array
    total: jax.Array


class CostModel(NamedTuple):
    """Pure functions of the MPC cost.

    Attributes:
      config: the static settings it was made with.
      init: ``init(key) -> LearnedCostParams``.
      cost: ``cost(x (n,), u (m,), t, cost_params) -> ()``, the iLQR callback.
      terms: ``terms(x, u, t, cost_params) -> CostTerms``, the same cost in parts.
    """

    config: CostConfig
    init: Callable[[jax.Array], LearnedCostParams]
    cost: Callable[[jax.Array, jax.Array, jax.Array, CostParams], jax.Array]
    terms: Callable[[jax.Array, jax.Array, jax.Array, CostParams], CostTerms]


def bind_cost_params(
    learned: LearnedCostParams,
    target: jax.Array,
    stats: NormStats,
    *,
    mask: jax.Array | None = None,
    gamma: float | jax.Array = 1.0,
    state_weight: float | jax.Array = 1.0,
    action_weight: float | jax.Array = DEFAULT_ACTION_WEIGHT,
    action_ref: jax.Array | None = None,
    flow: Any = None,
) -> CostParams:
    """Assembles a :class:`CostParams` with the defaults filled in.

    Args:
      learned: trainable parameters from ``CostModel.init``.
      target: ``(n,)`` or ``(T+1, n)`` target state(s), raw (not normalised).
      stats: observation statistics with ``(n,)`` arrays.
      mask: ``(n,)`` 0/1 mask of compared variables; ``None`` compares all.
      gamma: terminal cost weight.
      state_weight: stage-distance weight.
      action_weight: action-penalty weight.
      action_ref: ``(m,)`` or ``(T, m)`` reference of the action penalty; ``None`` is zero.
      flow: the parameters ``flow_fn`` reads (``stage="flow"``).

    Returns:
      The ``CostParams``; scalars become ``()`` arrays of the target's dtype.
    """
    target = jnp.asarray(target)
    n = stats.mean.shape[-1]
    if target.shape[-1] != n or target.ndim not in (1, 2):
        raise ValueError(f"target must have shape ({n},) or (T+1, {n}), got {target.shape}")
    dtype = target.dtype if jnp.issubdtype(target.dtype, jnp.floating) else jnp.float32
    mask = jnp.ones((n,), dtype) if mask is None else jnp.asarray(mask, dtype)
    if mask.shape != (n,):
        raise ValueError(f"mask must have shape ({n},), got {mask.shape}")
    action_ref = jnp.zeros((), dtype) if action_ref is None else jnp.asarray(action_ref, dtype)
    if action_ref.ndim > 2:
        raise ValueError(f"action_ref must have shape (m,) or (T, m), got {action_ref.shape}")
    return CostParams(
        learned=learned,
        target=target.astype(dtype),
        stats=stats,
        mask=mask,
        gamma=jnp.asarray(gamma, dtype),
        state_weight=jnp.asarray(state_weight, dtype),
        action_weight=jnp.asarray(action_weight, dtype),
        action_ref=action_ref,
        flow=flow,
    )


def without_learned_term(learned: LearnedCostParams) -> LearnedCostParams:
    """``learned`` with the terminal MLP's output layer zeroed, so ``learned = 0`` everywhere.

    ``alpha`` and every engineered term are left as they are: the cost of the same MPC without
    what the generator has learned (an ablation, e.g. ``bin/diagnose.py --learned-effect``).
    """
    def zero_out(path, x):
        return jnp.zeros_like(x) if any(getattr(k, "key", None) == "out" for k in path) else x

    return learned._replace(net=jax.tree_util.tree_map_with_path(zero_out, learned.net))


def make_cost(config: CostConfig, flow_fn: Callable[[jax.Array, jax.Array, Any], tuple[jax.Array, jax.Array]]
              | None = None) -> CostModel:
    """Builds the MPC cost's pure functions.

    Args:
      config: static settings; ``config.horizon`` is ``T``.
      flow_fn: ``flow_fn(x, u, flow_params) -> (residual (n,), next_target (n,))``, required by
        ``config.stage == "flow"`` (see the module docstring).

    Returns:
      A :class:`CostModel`.
    """
    n, horizon = config.obs_dim, config.horizon
    if config.stage == "flow" and flow_fn is None:
        raise ValueError("CostConfig.stage='flow' needs make_cost(config, flow_fn=...)")
    out = n if config.terminal_out_dim is None else config.terminal_out_dim
    net = MLP(hidden=config.hidden, out=out, activation=config.activation, out_scale=config.out_init_scale)
    alpha_logit0 = math.log(config.alpha_init) - math.log1p(-config.alpha_init)

    def init(key: jax.Array) -> LearnedCostParams:
        """Glorot-uniform terminal net; ``alpha = config.alpha_init``."""
        variables = net.init(key, jnp.zeros((2 * n,), jnp.float32))
        return LearnedCostParams(net=variables, alpha_logit=jnp.asarray(alpha_logit0, jnp.float32))

    def terms(x: jax.Array, u: jax.Array, t: jax.Array, params: CostParams) -> CostTerms:
        if x.shape != (n,) or u.shape != (config.action_dim,):
            raise ValueError(
                f"cost expects x ({n},) and u ({config.action_dim},) of one time step, "
                f"got {x.shape} and {u.shape}; vmap over time and problems"
            )
        stats = jax.lax.stop_gradient(params.stats)
        z_x = normalize(stats, x)
        if config.stage == "flow":
            residual, goal = flow_fn(x, u, params.flow)
            z_goal = params.mask * normalize(stats, goal)
            distance = jnp.where(t == horizon, 0.0, jnp.sum((params.mask * residual) ** 2))
            return _combine(z_x, z_goal, distance, u, t, params)
        if params.target.ndim == 2:
            if params.target.shape != (horizon + 1, n):
                raise ValueError(
                    f"a per-step target must have shape (T+1, n) = ({horizon + 1}, {n}), "
                    f"got {params.target.shape}"
                )
            goal = params.target[jnp.clip(t, 0, params.target.shape[0] - 1)]
        else:
            goal = params.target
        z_goal = params.mask * normalize(stats, goal)
        distance = jnp.sum((params.mask * z_x - z_goal) ** 2)
        return _combine(z_x, z_goal, distance, u, t, params)

    def _combine(z_x, z_goal, distance, u, t, params) -> CostTerms:
        ref = params.action_ref
        if ref.ndim == 2:
            if ref.shape != (horizon, config.action_dim):
                raise ValueError(f"a per-step action_ref must have shape (T, m) = ({horizon}, "
                                 f"{config.action_dim}), got {ref.shape}")
            ref = ref[jnp.clip(t, 0, horizon - 1)]
        action = jnp.sum((u - ref) ** 2)
        features = net.apply(params.learned.net, jnp.concatenate([z_x, z_goal]))
        learned = jnp.sum(features**2)
        alpha = jax.nn.sigmoid(params.learned.alpha_logit)
        stage = (1.0 - alpha) * params.state_weight * distance + params.action_weight * action
        terminal = params.gamma * ((1.0 - alpha) * distance + alpha * learned)
        total = jnp.where(t == horizon, terminal, stage)
        return CostTerms(distance=distance, action=action, learned=learned, alpha=alpha, total=total)

    def cost(x: jax.Array, u: jax.Array, t: jax.Array, params: CostParams) -> jax.Array:
        return terms(x, u, t, params).total

    return CostModel(config=config, init=init, cost=cost, terms=terms)
