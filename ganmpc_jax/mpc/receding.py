"""Receding-horizon control with iLQR: plan from the current state, apply the first action.

Notation as in `ilqr`: a plan has controls (T, m). Between steps the previous plan, shifted by one
step, warm-starts the next solve (`shift`), or a given guess does (e.g. a BC policy's actions). All
functions are pure and jit/vmap-able: `mpc_step` inside a `lax.scan` over an episode, and `vmap`
over a batch of environments (`receding_horizon` is that scan).

    solve = functools.partial(mpc.ilqr, cost, dynamics, num_iterations=10, u_min=-1.0, u_max=1.0)
    step = mpc.mpc_step(lambda x, us: solve(x, us, cost_params, dyn_params), x, us_prev)
    env_state = env.step(env_state, step.action)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from ganmpc_jax.mpc.ilqr import ILQRResult

__all__ = ["MPCStep", "EpisodeStep", "mpc_step", "receding_horizon", "shift"]

# (x (n,), us_guess (T, m)) -> ILQRResult
Solver = Callable[[jax.Array, jax.Array], ILQRResult]


class MPCStep(NamedTuple):
    """One receding-horizon decision.

    Attributes:
        action: (m,) the plan's first control, to apply now.
        us_next: (T, m) the plan shifted by one step: the warm start for the next state.
        result: the `ILQRResult` of the plan.
    """

    action: jax.Array
    us_next: jax.Array
    result: ILQRResult


class EpisodeStep(NamedTuple):
    """What `receding_horizon` records per step (stacked over the episode by the scan).

    Attributes:
        x: (n,) the state planned from.
        action: (m,) the action applied.
        plan_cost: () the plan's cost.
        converged: () bool, whether the plan's iLQR converged.
    """

    x: jax.Array
    action: jax.Array
    plan_cost: jax.Array
    converged: jax.Array


def shift(us: jax.Array, fill: str | float = "last") -> jax.Array:
    """Shifts a plan one step earlier: us[1:], then a last control.

    Args:
        us: (T, m) plan.
        fill: "last" repeats the final control; a number fills the new last step with it.

    Returns:
        (T, m).
    """
    if isinstance(fill, str):
        if fill != "last":
            raise ValueError(f"shift: fill must be 'last' or a number, got {fill!r}")
        tail = us[-1:]
    else:
        tail = jnp.full_like(us[-1:], fill)
    return jnp.concatenate([us[1:], tail], axis=0)


def mpc_step(solve: Solver, x: jax.Array, us_guess: jax.Array, *, fill: str | float = "last") -> MPCStep:
    """Plans from x with a warm start and returns the first action.

    Args:
        solve: (x, us_guess) -> ILQRResult, e.g. a partial of `ilqr` with the callbacks, the
            parameters and the static settings bound.
        x: (n,) current state.
        us_guess: (T, m) warm start: the previous `MPCStep.us_next`, or another guess (a BC
            policy's actions).
        fill: how `shift` fills the last step of `us_next`.

    Returns:
        An `MPCStep`.
    """
    res = solve(x, us_guess)
    return MPCStep(action=res.us[0], us_next=shift(res.us, fill), result=res)


def receding_horizon(
    solve: Solver,
    env_step: Callable[[Any, jax.Array], tuple[Any, jax.Array]],
    env_state: Any,
    x: jax.Array,
    us_init: jax.Array,
    *,
    num_steps: int,
    guess: Callable[[jax.Array, jax.Array], jax.Array] | None = None,
    fill: str | float = "last",
) -> tuple[tuple[Any, jax.Array, jax.Array], EpisodeStep]:
    """Runs an episode of receding-horizon control as one `lax.scan`.

    Args:
        solve: (x, us_guess) -> ILQRResult.
        env_step: (env_state, action (m,)) -> (env_state, x_next (n,)): the real system (e.g. an
            MJX env step followed by its observation).
        env_state: initial state of the real system (any pytree).
        x: (n,) initial state as the planner sees it.
        us_init: (T, m) warm start for the first plan.
        num_steps: static episode length.
        guess: optional (x, us_shifted) -> (T, m) warm start for each plan, e.g. a BC policy's
            actions along the model; default: the previous plan shifted.
        fill: how `shift` fills the last step of a shifted plan.

    Returns:
        (final env_state, final x, final shifted plan) and the per-step `EpisodeStep`, stacked
        with a leading axis num_steps.
    """

    def body(carry, _):
        state, x_t, us_prev = carry
        us_guess = us_prev if guess is None else guess(x_t, us_prev)
        step = mpc_step(solve, x_t, us_guess, fill=fill)
        state, x_next = env_step(state, step.action)
        record = EpisodeStep(x=x_t, action=step.action, plan_cost=step.result.cost, converged=step.result.converged)
        return (state, x_next, step.us_next), record

    return jax.lax.scan(body, (env_state, x, us_init), None, length=num_steps)
