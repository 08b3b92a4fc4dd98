"""What brax 0.14.2's agents need from us, kept apart from our code: a jax-0.10 shim and an env wrapper.

brax 0.14.2's agents call ``jax.device_put_replicated``, which jax 0.10 removed; :func:`brax_compat`
restores it for the duration of a brax call only (drop it once brax publishes its fix). Training
episodes start from fresh random initial states (:class:`FullResetWrapper`), not from brax's cached
first state.
"""

from __future__ import annotations

import contextlib

import jax
import jax.numpy as jnp
import numpy as np
import ganmpc_jax.envs.base  # noqa: F401  (first: it imports brax and mjx without mjx's stdout chatter)
from brax.envs.base import Wrapper

__all__ = ["FullResetWrapper", "brax_compat", "full_reset_wrap"]


def _single_device_unpmap(v):
    """brax's ``sac.train._unpmap`` returns shard views whose shardings differ from call to call,
    so its evaluator recompiles at every evaluation (12 s for pendulum, 54 s for cheetah on a
    2-core CPU instead of ~0.1 s and ~3 s); plain host-to-device copies compile once."""
    return jax.tree.map(lambda x: jnp.asarray(np.asarray(x.addressable_shards[0].data).squeeze(0)), v)


@contextlib.contextmanager
def brax_compat():
    """Provides ``jax.device_put_replicated`` (removed in jax 0.10) while brax trains, and an
    ``_unpmap`` for brax's SAC that does not make its evaluator recompile (both restored after).

    Only the replicate-onto-devices behaviour brax needs: each leaf gets a new leading axis, one
    slice per device, sharded over those devices.
    """
    from brax.training.agents.sac import train as sac_train

    saved_unpmap = sac_train._unpmap
    sac_train._unpmap = _single_device_unpmap
    had = hasattr(jax, "device_put_replicated")
    if not had:
        def device_put_replicated(x, devices):
            devices = list(devices)
            mesh = jax.sharding.Mesh(np.array(devices), ("d",))
            sharding = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("d"))
            return jax.tree.map(
                lambda a: jax.device_put(jnp.stack([jnp.asarray(a)] * len(devices)), sharding), x)
        jax.device_put_replicated = device_put_replicated
    try:
        yield
    finally:
        sac_train._unpmap = saved_unpmap
        if not had:
            del jax.device_put_replicated


def full_reset_wrap(env, episode_length: int = 1000, action_repeat: int = 1, randomization_fn=None):
    """brax's training wrapper with full resets: a finished episode restarts from a fresh draw."""
    from brax.envs.wrappers import training as bw

    if randomization_fn is not None:
        raise ValueError("domain randomisation is not used for demonstrators")
    return FullResetWrapper(bw.EpisodeWrapper(bw.VmapWrapper(env), episode_length, action_repeat))


class FullResetWrapper(Wrapper):
    """Resets finished episodes from fresh random draws (one ``lax.cond`` on the whole batch).

    brax's ``AutoResetWrapper`` restarts every episode from the state cached at the first reset;
    a demonstrator trained that way sees one initial state per env slot. This draws new ones. Our
    episodes have a fixed length, so the whole batch finishes together and the (costly, for the
    cheetah's 200 settling steps) reset runs once per episode, not once per step.
    """

    def reset(self, rng: jax.Array):
        state = self.env.reset(rng)
        state.info["reset_key"] = jax.vmap(lambda k: jax.random.fold_in(k, 1))(rng)
        return state

    def step(self, state, action):
        if "steps" in state.info:
            steps = jnp.where(state.done, jnp.zeros_like(state.info["steps"]), state.info["steps"])
            state.info.update(steps=steps)
        state = state.replace(done=jnp.zeros_like(state.done))
        state = self.env.step(state, action)

        def do_reset(state):
            keys = jax.vmap(lambda k: jax.random.split(k, 2))(state.info["reset_key"])
            fresh = self.env.reset(keys[:, 1])
            done = state.done.astype(bool)

            def pick(a, b):
                return jnp.where(jnp.reshape(done, done.shape + (1,) * (a.ndim - 1)), a, b)

            info = dict(state.info)
            info["reset_key"] = keys[:, 0]
            return state.replace(pipeline_state=jax.tree.map(pick, fresh.pipeline_state, state.pipeline_state),
                                 obs=pick(fresh.obs, state.obs), info=info)

        return jax.lax.cond(jnp.any(state.done > 0), do_reset, lambda s: s, state)
