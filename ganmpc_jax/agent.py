"""The Learnable-MPC agent: the models of a configuration, the MPC planner, and rollouts.

Notation: ``n`` observation size, ``m`` action size, ``H`` the MPC horizon, ``P`` the generator
rollout length.

:func:`make_models` builds every static pure function of a :class:`~ganmpc_jax.config.TrainConfig`;
a :class:`Policy` is the pytree of parameters the MPC reads. The planner solves iLQR over the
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
    return Models(
        config=config,
        env=env,
        dynamics=make_dynamics(DynamicsConfig(n, m, config.dyn_hidden, config.activation)),
        policy=make_policy(PolicyConfig(n, m, config.policy_hidden)),
        next_state=make_next_state(NextStateConfig(n, config.next_state_hidden)),
        cost=make_cost(CostConfig(n, m, config.horizon, config.cost_hidden, config.activation,
                                    out_init_scale=float(config.cost_init_scale))),
        discriminator=make_discriminator(DiscriminatorConfig(n, config.disc_hidden)),
        mask=tuple(float(v) for v in state_mask(env, config)),  # a tuple keeps Models hashable
    )


class Policy(NamedTuple):
    """What the MPC policy reads: the learned models and the cost's hyperparameters."""

    dyn: Any
    cost: Any
    bc: Any
    ns: Any
    obs_stats: NormStats
    gamma: jax.Array
    action_weight: jax.Array


# ------------------------------------------------------------------------------ the MPC


def make_planner(models: Models) -> Callable[[Policy, jax.Array], Any]:
    """``plan(policy, obs (n,)) -> ILQRResult``, the Learnable-MPC solve of one state.

    The initial control guess is the BC policy rolled out in the learned model (the paper sets
    ``a_t = pi_BC(s~_t)``); the targets over the horizon are ``N_Psi`` applied repeatedly from the
    current state (the demonstrator's predicted path), so the terminal target is where the
    demonstrator would be ``H`` steps on.
    """
    cfg = models.config
    H = cfg.horizon
    mask = jnp.asarray(models.mask)

    def plan(policy: Policy, obs: jax.Array):
        def bc_step(x, _):
            u = models.policy.apply(policy.bc, x)
            return models.dynamics.apply(policy.dyn, x, u), u

        _, us_init = jax.lax.scan(bc_step, obs, None, length=H)
        goals = models.next_state.predict_horizon(policy.ns, obs, H)  # (H, n)
        target = jnp.concatenate([obs[None], goals], axis=0)  # (H+1, n)
        action_ref = jax.lax.stop_gradient(us_init) if cfg.action_ref == "guess" else None
        cost_params = bind_cost_params(policy.cost, jax.lax.stop_gradient(target), policy.obs_stats,
                                       mask=mask, gamma=policy.gamma, action_weight=policy.action_weight,
                                       action_ref=action_ref)
        return mpc.ilqr(models.cost.cost, models.dynamics.dynamics, obs, us_init, cost_params, policy.dyn,
                        num_iterations=cfg.ilqr_iterations, u_min=-jnp.ones(models.env.action_size),
                        u_max=jnp.ones(models.env.action_size))

    return plan


def make_actor(models: Models) -> Callable[[Policy, jax.Array], jax.Array]:
    """``act(policy, obs (n,)) -> action (m,)``: the MPC's first action, or BC's for ``bc``."""
    if models.config.algo == "bc":
        return lambda policy, obs: models.policy.apply(policy.bc, obs)
    plan = make_planner(models)
    return lambda policy, obs: plan(policy, obs).us[0]


def make_episode_chunks(models: Models):
    """``(start, advance)``: episodes in the real env with the policy, in pieces of any length.

    ``start(key, physics, num) -> states`` draws ``num`` initial states (episode ``i`` from
    ``jax.random.split(key, num)[i]``); ``advance(policy, states, physics, steps) -> (states,
    (obs (num, steps, n), actions (num, steps, m), rewards (num, steps)))`` runs ``steps`` more
    control steps (``obs`` are the observations the actions were taken in). :func:`env_rollouts`
    is one ``advance`` of the whole length; the CLI chains several for its progress bar.
    """
    env, act = models.env, make_actor(models)

    def start(key, physics, num):
        return jax.vmap(lambda k: env.reset(k, physics=physics))(jax.random.split(key, num))

    def advance(policy, states, physics, steps):
        def episode(state):
            def step(state, _):
                action = act(policy, state.obs)
                nxt = env.step(state, action, physics=physics)
                return nxt, (state.obs, action, nxt.reward)

            return jax.lax.scan(step, state, None, length=steps)

        return jax.vmap(episode)(states)

    return start, advance


def env_rollouts(models: Models, policy: Policy, physics, key: jax.Array, num: int, length: int):
    """``num`` episodes of ``length`` steps in the real env with the policy (vmapped).

    Returns:
      ``(obs (num, length+1, n), actions (num, length, m), rewards (num, length))``.
    """
    start, advance = make_episode_chunks(models)
    last, (obs, actions, rewards) = advance(policy, start(key, physics, num), physics, length)
    return jnp.concatenate([obs, last.obs[:, None]], axis=1), actions, rewards


def make_generator(models: Models):
    """``generate(policy, x0 (n,)) -> (states (P, n), actions (P-1, m))`` in the learned model.

    With ``gen_rollout="receding"`` each step solves the MPC from the current model state and
    applies its first action: the receding-horizon rollout of Section 4 (P-1 solves). With
    ``"plan"`` the rollout is the first P states of the one plan iLQR makes from ``x0`` (one
    solve; what the authors' code does; needs ``P <= H + 1``). Both are differentiable in the
    cost parameters through the solver's implicit gradients.
    """
    plan = make_planner(models)
    P = models.config.gen_len

    def generate(policy: Policy, x0: jax.Array):
        if models.config.gen_rollout == "plan":  # one solve: the first P states iLQR plans from x0
            result = plan(policy, x0)
            return result.xs[:P], result.us[: P - 1]

        def step(x, _):
            u = plan(policy, x).us[0]
            return models.dynamics.apply(policy.dyn, x, u), (x, u)

        x_last, (xs, us) = jax.lax.scan(step, x0, None, length=P - 1)
        return jnp.concatenate([xs, x_last[None]], axis=0), us

    return generate
