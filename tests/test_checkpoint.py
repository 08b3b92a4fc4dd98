"""Orbax checkpoints: what a restore hands back."""

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax import checkpoint


def _state():
    return {"w": jnp.arange(6.0).reshape(3, 2), "step": jnp.int32(4), "key": jax.random.PRNGKey(0)}


def test_a_restored_state_lowers_to_the_program_of_a_fresh_one(tmp_path):
    """A resumed run must not compile its step again. The CLI compiles it ahead of time
    (``jit(...).lower(state).compile()``), and a state committed to a device, as orbax restores
    it, lowers to another program than a fresh one: no cache, in memory or on disk, would hit."""
    step = jax.jit(lambda state: jax.tree.map(lambda x: x + 1, state))
    fresh = _state()
    checkpoint.save(tmp_path, 0, fresh)
    at, restored = checkpoint.restore(tmp_path, fresh)
    assert at == 0
    assert step.lower(restored).as_text() == step.lower(fresh).as_text()
    for a, b in zip(jax.tree.leaves(fresh), jax.tree.leaves(restored)):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
