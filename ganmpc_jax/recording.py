"""Recording demonstrations: roll a policy out in one of our envs and keep every control step.

``record`` returns the arrays in the :mod:`ganmpc_jax.demos` layout (``demos.save`` writes them);
``feedback_policy`` is a fixed stand-in demonstrator for tests and timings.
"""

from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["feedback_policy", "record"]


def record(env, policy: Callable[[jax.Array], jax.Array], *, num_episodes: int, seed: int,
           action_repeat: int = 1, num_steps: int | None = None) -> dict[str, np.ndarray]:
    """Rolls out ``policy`` from fresh initial states and records every control step.

    Args:
      env: a ``ganmpc_jax.envs`` env.
      policy: ``obs (obs_dim,) -> action (act_dim,)``.
      num_episodes: N, run as one vmapped batch.
      seed: episode ``i`` starts from ``env.reset(jax.random.split(PRNGKey(seed), N)[i])``.
      action_repeat: the policy acts every ``action_repeat`` steps and its action is held.
      num_steps: T, default ``env.episode_length``.

    Returns:
      dict of NumPy arrays in the :mod:`ganmpc_jax.demos` layout.
    """
    T = env.episode_length if num_steps is None else num_steps

    def episode(key):
        state = env.reset(key)

        def step(carry, t):
            state, held = carry
            action = jnp.where(t % action_repeat == 0, policy(state.obs), held)
            nxt = env.step(state, action)
            out = (state.obs, action, nxt.reward, state.pipeline_state.qpos, state.pipeline_state.qvel)
            return (nxt, action), out

        (last, _), (obs, act, rew, qpos, qvel) = jax.lax.scan(
            step, (state, jnp.zeros(env.action_size)), jnp.arange(T))
        cat = lambda xs, x: jnp.concatenate([xs, x[None]], axis=0)
        return dict(obs=cat(obs, last.obs), actions=act, rewards=rew,
                    qpos=cat(qpos, last.pipeline_state.qpos), qvel=cat(qvel, last.pipeline_state.qvel))

    keys = jax.random.split(jax.random.PRNGKey(seed), num_episodes)
    out = jax.jit(jax.vmap(episode))(keys)
    return {k: np.asarray(v, np.float32) for k, v in out.items()}


def feedback_policy(env) -> Callable[[jax.Array], jax.Array]:
    """A fixed smooth feedback policy, ``tanh(sum(g * obs))``: a temporary stand-in demonstrator.

    It is no expert (it earns little reward); it gives real transitions of the task for tests and
    timings before trained demonstrators exist. Anything recorded with it says so in its metadata.
    """
    gain = jnp.linspace(0.5, 1.5, env.observation_size)
    return lambda obs: jnp.tanh(jnp.sum(gain * obs) * jnp.ones(env.action_size))
