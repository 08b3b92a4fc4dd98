"""The Learnable-MPC agent: the models of a configuration, the MPC planner, and rollouts.

Notation: ``n`` observation size, ``m`` action size, ``H`` the MPC horizon, ``P`` the generator
rollout length.

:func:`make_models` builds every static pure function of a :class:`~ganmpc_jax.config.TrainConfig`;
a :class:`MPCParams` is the pytree of parameters the MPC reads. The planner solves iLQR over the
learned dynamics with the parameterised cost; :func:`env_rollouts` drives the real MJX env with it
(vmapped over episodes), :func:`make_generator` rolls it out in the learned model.
"""

from __future__ import annotations

import functools
from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax import envs, mpc
from ganmpc_jax.config import TrainConfig
from ganmpc_jax.models.cost import CostConfig, bind_cost_params, make_cost
from ganmpc_jax.models.discriminator import DiscriminatorConfig, make_discriminator
from ganmpc_jax.models.dynamics import DynamicsConfig, make_dynamics
from ganmpc_jax.models.next_state import NextStateConfig, make_next_state
from ganmpc_jax.models.policy import PolicyConfig, make_policy
from ganmpc_jax.models.value import ValueConfig, make_value
from ganmpc_jax.normalize import NormStats


# --------------------------------------------------------------------------------- models


class Models(NamedTuple):
    """The static pure functions of one configuration (never crosses a jit boundary as data)."""

    config: TrainConfig
    env: Any
    dynamics: Any
    policy: Any
    next_state: Any
    cost: Any
    discriminator: Any
    mask: tuple[float, ...]
    value: Any = None  # the occupancy value's functions, with ``config.terminal_value > 0`` (MPC algorithms)


def state_mask(env, config: TrainConfig) -> np.ndarray:
    """``(n,)`` 0/1 mask of the observation entries the demonstrator's states expose.

    ``"partial"`` is the paper's cheetah table A.5: every position kept, every velocity masked
    except ``rootx``'s, the first entry of dm_control's ``velocity`` observation.
    """
    mask = np.ones(env.observation_size, np.float32)
    if config.state_mask == "partial":
        start, stop = env.observation_layout["velocity"]
        mask[start + 1: stop] = 0.0
    return mask


def make_models(config: TrainConfig, env=None) -> Models:
    """Builds the env and every model of ``config`` (static).

    With ``env=None`` the result is cached per config, so that the jitted functions built on it
    (:func:`ganmpc_jax.train.compiled`) are traced once per process.
    """
    if env is None:
        return _make_models_cached(config)
    return _build_models(config, env)


@functools.lru_cache(maxsize=32)
def _make_models_cached(config: TrainConfig) -> Models:
    return _build_models(config, envs.make(config.task))


def _build_models(config: TrainConfig, env) -> Models:
    n, m = env.observation_size, env.action_size
    dynamics = make_dynamics(DynamicsConfig(n, m, config.dyn_hidden, config.activation, config.dyn_ensemble))
    next_state = make_next_state(NextStateConfig(n, config.next_state_hidden))

    policy = make_policy(PolicyConfig(n, m, config.policy_hidden))

    def flow_fn(x, u, params):
        """The imitator's predicted transition against the demonstrator's, in units of the
        demonstrator's per-step change (``stage_cost="flow"``); ``params = (dyn, dyn_demo, bc)``.

        The demonstrator's next state from ``x`` is the demonstrator-dynamics model (pre-trained on
        its transitions, frozen) under the BC action: N_Psi's prediction made of two models fitted
        to the demonstrations. Their errors largely cancel against the imitator's model, which was
        fine-tuned from the same start, so the residual measures the difference in control effect
        (BENCHMARKS.md: with N_Psi's own MLP the residual's error is as large as a holding torque's
        effect, and the pendulum falls at the top)."""
        dyn, dyn_demo, bc = params
        want = dynamics.apply(dyn_demo, x, policy.apply(bc, x))
        return (dynamics.apply(dyn, x, u) - want) / dyn_demo.stats.delta.std, want

    return Models(
        config=config,
        env=env,
        dynamics=dynamics,
        policy=policy,
        next_state=next_state,
        cost=make_cost(CostConfig(n, m, config.horizon, config.cost_hidden, config.activation,
                                  out_init_scale=float(config.cost_init_scale), stage=config.stage_cost),
                       flow_fn=flow_fn),
        discriminator=make_discriminator(DiscriminatorConfig(n, config.disc_hidden)),
        mask=tuple(float(v) for v in state_mask(env, config)),  # a tuple keeps Models hashable
        value=(make_value(ValueConfig(n, discount=float(config.value_discount),
                                      bandwidth=float(config.value_bandwidth)))
               if config.terminal_value > 0 and config.algo != "bc" else None),  # BC plans nothing
    )


class MPCParams(NamedTuple):
    """What the MPC policy reads: the learned models and the cost's hyperparameters."""

    dyn: Any
    cost: Any
    bc: Any
    ns: Any
    obs_stats: NormStats
    gamma: jax.Array
    action_weight: jax.Array
    dyn_demo: Any = None  # the pre-trained (demonstrator's) dynamics, for stage_cost="flow"
    value: Any = None  # the occupancy value's parameters, for terminal_value > 0
    demo_paths: Any = None  # ``(D, T+1, n)`` demonstrations' states, for track_target="nearest_demo"


# ------------------------------------------------------------------------------ the MPC


def with_terminal_value(cost: Callable[..., jax.Array], value: Callable[[Any, jax.Array], jax.Array],
                        weight: float, horizon: int) -> Callable[..., jax.Array]:
    """``cost`` plus ``weight (1 - value(x))`` at ``t == horizon``; its params are ``(cost's, value's)``."""

    def cost_fn(x, u, t, params):
        cost_params, value_params = params
        extra = weight * (1.0 - value(value_params, x))
        return cost(x, u, t, cost_params) + jnp.where(t == horizon, extra, 0.0)

    return cost_fn


def nearest_demo_path(paths: jax.Array, stats: NormStats, obs: jax.Array, horizon: int,
                      mask: jax.Array) -> jax.Array:
    """``(H, n)``: the ``horizon`` demonstration states that followed the demonstrator's state
    nearest to ``obs`` (``paths (D, T+1, n)``; distance in ``stats.std`` units over the entries
    where ``mask`` is 1; only states with ``horizon`` successors are candidates)."""
    D, T1, n = paths.shape
    starts = T1 - horizon
    if starts < 1:
        raise ValueError(f"track_target='nearest_demo' needs demonstrations longer than the horizon "
                         f"({horizon}), got {T1} states each")
    d = jnp.sum(mask * ((paths[:, :starts] - obs) / stats.std) ** 2, axis=-1)  # (D, starts)
    i = jnp.argmin(d.reshape(-1))
    r, t = i // starts, i % starts
    return jax.lax.dynamic_slice(paths, (r, t + 1, 0), (1, horizon, n))[0]


def track_goals(models: Models, policy: MPCParams, obs: jax.Array) -> jax.Array:
    """``(H, n)``: the ``track`` cost's targets from ``obs`` over the horizon, by ``track_target``:
    ``N_Psi`` applied ``H`` times, or :func:`nearest_demo_path` over ``policy.demo_paths``."""
    H = models.config.horizon
    if models.config.track_target == "nearest_demo":
        return nearest_demo_path(policy.demo_paths, policy.obs_stats, obs, H, jnp.asarray(models.mask))
    return models.next_state.predict_horizon(policy.ns, obs, H)


def make_planner(models: Models) -> Callable[..., Any]:
    """``plan(policy, obs (n,), us_guess=None, use_guess=True) -> ILQRResult``, the Learnable-MPC
    solve of one state.

    The initial control guess is ``us_guess`` where given and ``use_guess`` (a traced bool: a warm
    start), else the BC policy rolled out in the learned model (the paper sets
    ``a_t = pi_BC(s~_t)``). With ``stage_cost="track"`` the targets over the horizon are ``N_Psi``
    applied repeatedly from the current state (the demonstrator's predicted path), so the terminal
    target is where the demonstrator would be ``H`` steps on (``track_target="nearest_demo"``: the
    ``H`` demonstration states after the one nearest the current state, :func:`nearest_demo_path`,
    instead; both :func:`track_goals`). With ``stage_cost="flow"`` there is
    no target path: the stage distance compares each planned transition with the demonstrator's
    from the same planned state (``flow_fn`` in :func:`make_models`; see
    :mod:`ganmpc_jax.models.cost`). The BC plan is the action penalty's reference
    (``action_ref="guess"``) whatever the initial guess.
    """
    cfg = models.config
    H = cfg.horizon
    mask = jnp.asarray(models.mask)
    cost_fn = models.cost.cost
    if models.value is not None:  # terminal_value > 0: plus w (1 - V(x_H)) at the terminal call
        cost_fn = with_terminal_value(cost_fn, models.value.apply, float(cfg.terminal_value), H)

    def plan(policy: MPCParams, obs: jax.Array, us_guess: jax.Array | None = None, use_guess=True):
        def bc_step(x, _):
            u = models.policy.apply(policy.bc, x)
            return models.dynamics.apply(policy.dyn, x, u), u

        _, us_bc = jax.lax.scan(bc_step, obs, None, length=H)
        if cfg.stage_cost == "flow":  # the flow cost reads no target: skip N_Psi's H-step path
            target = obs
        else:
            target = jnp.concatenate([obs[None], track_goals(models, policy, obs)], axis=0)  # (H+1, n)
        action_ref = jax.lax.stop_gradient(us_bc) if cfg.action_ref == "guess" else None
        flow = jax.lax.stop_gradient((policy.dyn, policy.dyn_demo, policy.bc)) if cfg.stage_cost == "flow" else None
        cost_params = bind_cost_params(policy.cost, jax.lax.stop_gradient(target), policy.obs_stats,
                                       mask=mask, gamma=policy.gamma, action_weight=policy.action_weight,
                                       action_ref=action_ref, flow=flow)
        us_init = us_bc if us_guess is None else jnp.where(use_guess, jax.lax.stop_gradient(us_guess), us_bc)
        if models.value is not None:
            cost_params = (cost_params, jax.lax.stop_gradient(policy.value))
        return mpc.ilqr(cost_fn, models.dynamics.dynamics, obs, us_init, cost_params, policy.dyn,
                        num_iterations=cfg.ilqr_iterations, u_min=-jnp.ones(models.env.action_size),
                        u_max=jnp.ones(models.env.action_size), cost_tol=cfg.ilqr_cost_tol,
                        line_search_mode=cfg.ilqr_line_search)

    return plan


class MPCCarry(NamedTuple):
    """What the receding-horizon policy carries between steps (one episode's worth).

    Attributes:
      us: ``(H, m)`` the previous plan shifted by one stage (the warm start), zeros before the first.
      started: ``()`` bool, whether ``us`` holds a plan yet (else the BC guess is used).
      iterations: ``()`` iLQR iterations spent so far (for reports).
      steps: ``()`` decisions taken so far.
    """

    us: jax.Array
    started: jax.Array
    iterations: jax.Array
    steps: jax.Array


def make_receding_actor(models: Models):
    """``(init, act)``: the MPC policy with its carry; the one receding-horizon loop of the package.

    ``init() -> MPCCarry``; ``act(policy, carry, obs (n,)) -> (carry, action (m,))``. Each decision
    is one :func:`ganmpc_jax.mpc.mpc_step`: with ``mpc_guess="warm"`` the solve starts from the
    previous plan shifted by one stage (the BC guess at the first step), with ``"bc"`` from the BC
    guess every time. For ``algo="bc"`` the action is the BC policy's.
    """
    cfg = models.config
    H, m = cfg.horizon, models.env.action_size
    plan = make_planner(models)

    def init() -> MPCCarry:
        return MPCCarry(jnp.zeros((H, m), jnp.float32), jnp.bool_(False), jnp.int32(0), jnp.int32(0))

    def act(policy: MPCParams, carry: MPCCarry, obs: jax.Array):
        if cfg.algo == "bc":
            return carry._replace(steps=carry.steps + 1), models.policy.apply(policy.bc, obs)
        if cfg.mpc_guess == "warm":
            def solve(x, us_guess):  # the BC guess until a plan exists (a select: no second solve)
                return plan(policy, x, us_guess, carry.started)
        else:
            def solve(x, us_guess):
                return plan(policy, x)
        step = mpc.mpc_step(solve, obs, carry.us)
        new = MPCCarry(step.us_next, jnp.bool_(True), carry.iterations + step.result.iterations, carry.steps + 1)
        return new, step.action

    return init, act


class EpisodeState(NamedTuple):
    """The state of a batch of episodes between pieces: the env states and the policy's carries."""

    env: Any
    mpc: MPCCarry


def make_episode_chunks(models: Models):
    """``(start, advance)``: episodes in the real env with the policy, in pieces of any length.

    ``start(key, physics, num) -> EpisodeState`` draws ``num`` initial states (episode ``i`` from
    ``jax.random.split(key, num)[i]``); ``advance(policy, states, physics, steps) -> (states,
    (obs (num, steps, n), actions (num, steps, m), rewards (num, steps)))`` runs ``steps`` more
    control steps (``obs`` are the observations the actions were taken in), the MPC's warm start
    carried across pieces. :func:`env_rollouts` is one ``advance`` of the whole length; the CLI
    chains several for its progress bar. ``states.mpc.iterations / states.mpc.steps`` is the mean
    iLQR iterations per decision.
    """
    env = models.env
    init, act = make_receding_actor(models)

    def start(key, physics, num):
        env_states = jax.vmap(lambda k: env.reset(k, physics=physics))(jax.random.split(key, num))
        return EpisodeState(env_states, jax.vmap(lambda _: init())(jnp.arange(num)))

    def advance(policy, states, physics, steps):
        def episode(env_state, carry):
            def step(c, _):
                state, carry = c
                carry, action = act(policy, carry, state.obs)
                nxt = env.step(state, action, physics=physics)
                return (nxt, carry), (state.obs, action, nxt.reward)

            (env_state, carry), out = jax.lax.scan(step, (env_state, carry), None, length=steps)
            return EpisodeState(env_state, carry), out

        if models.config.episode_batching == "map":  # one episode at a time: each solve exits on its own
            return jax.lax.map(lambda a: episode(*a), (states.env, states.mpc))
        return jax.vmap(episode)(states.env, states.mpc)

    return start, advance


def env_rollouts(models: Models, policy: MPCParams, physics, key: jax.Array, num: int, length: int):
    """``num`` episodes of ``length`` steps in the real env with the policy (vmapped).

    Returns:
      ``(obs (num, length+1, n), actions (num, length, m), rewards (num, length))``.
    """
    start, advance = make_episode_chunks(models)
    last, (obs, actions, rewards) = advance(policy, start(key, physics, num), physics, length)
    return jnp.concatenate([obs, last.env.obs[:, None]], axis=1), actions, rewards


def make_generator(models: Models):
    """``generate(policy, x0 (n,)) -> (states (P, n), actions (P-1, m))`` in the learned model.

    With ``gen_rollout="receding"`` each step solves the MPC from the current model state and
    applies its first action: the receding-horizon rollout of Section 4 (P-1 solves, warm-started
    as ``mpc_guess`` says). With
    ``"plan"`` the rollout is the first P states of the one plan iLQR makes from ``x0`` (one
    solve; what the authors' code does; needs ``P <= H + 1``). Both are differentiable in the
    cost parameters through the solver's implicit gradients.
    """
    plan = make_planner(models)
    init, act = make_receding_actor(models)
    P = models.config.gen_len

    def generate(policy: MPCParams, x0: jax.Array):
        if models.config.gen_rollout == "plan":  # one solve: the first P states iLQR plans from x0
            result = plan(policy, x0)
            return result.xs[:P], result.us[: P - 1]

        def step(c, _):
            x, carry = c
            carry, u = act(policy, carry, x)
            return (models.dynamics.apply(policy.dyn, x, u), carry), (x, u)

        (x_last, _), (xs, us) = jax.lax.scan(step, (x0, init()), None, length=P - 1)
        return jnp.concatenate([xs, x_last[None]], axis=0), us

    return generate
