"""MJX versions of three DeepMind Control Suite tasks, with imitator physics.

>>> import jax, jax.numpy as jnp
>>> from ganmpc_jax import envs
>>> env = envs.make("pendulum", pole_mass=3.0)
>>> state = env.reset(jax.random.key(0))
>>> state = env.step(state, jnp.zeros(env.action_size))

Variants of one task share one compiled step::

    stacked = envs.stack([envs.physics_params("pendulum", pole_mass=m) for m in (1, 2, 3, 4)])
    states = jax.vmap(env.reset)(keys, stacked)
    states = jax.vmap(env.step)(states, actions, stacked)
"""

from ganmpc_jax.envs.base import EPISODE_LENGTH, DmControlEnv, PhysicsParams, Task, stack
from ganmpc_jax.envs.registry import REGISTRY, TASKS, get_task, make, physics_keywords, physics_params
from ganmpc_jax.envs.rewards import tolerance

__all__ = [
    "TASKS",
    "REGISTRY",
    "EPISODE_LENGTH",
    "DmControlEnv",
    "PhysicsParams",
    "Task",
    "get_task",
    "make",
    "physics_keywords",
    "physics_params",
    "stack",
    "tolerance",
]
