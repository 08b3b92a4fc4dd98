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


def test_a_checkpoint_saved_on_a_gpu_restores_here():
    """A run trained on a GPU is evaluated, rendered or resumed on a laptop. ``tests/data/
    gpu_checkpoint`` is ``checkpoint.save(dir, 3, {"w": arange(6).reshape(2, 3), "n": 7})`` on a
    lent NVIDIA H100 (jax 0.11.2, 2026-12-25); its leaves record the sharding ``cuda:0``. Restored
    against an abstract target, as ``runs.load_policy`` does (``jax.ShapeDtypeStruct``s, no
    sharding), orbax asked for that topology and refused ("Topology mismatch detected") until each
    leaf was placed on this process's default device."""
    import pathlib

    folder = pathlib.Path(__file__).parent / "data" / "gpu_checkpoint"
    meta = (folder / "3" / "default" / "_sharding").read_text()
    assert "cuda:0" in meta  # the file really comes from a GPU
    like = {"w": jax.ShapeDtypeStruct((2, 3), jnp.float32), "n": jax.ShapeDtypeStruct((), jnp.int32)}
    step, state = checkpoint.restore(folder, like)
    assert step == 3
    np.testing.assert_array_equal(np.asarray(state["w"]), np.arange(6.0, dtype=np.float32).reshape(2, 3))
    assert int(state["n"]) == 7 and state["w"].devices() == {jax.devices()[0]}
