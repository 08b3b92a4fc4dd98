"""Orbax checkpoints of a run's state pytree, one numbered step per training iteration.

A run folder holds ``checkpoints/<iteration>/`` (orbax) and nothing here ever deletes a checkpoint
that is not older than the ``max_to_keep`` newest. Restoring needs an abstract target of the same
structure (``jax.ShapeDtypeStruct`` leaves), so a corrupt or mismatched checkpoint gives a clear
error rather than a wrong state.
"""

from __future__ import annotations

from ganmpc_jax.errors import CheckpointError  # noqa: F401  (re-exported: checkpoint.CheckpointError)

import pathlib
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import orbax.checkpoint as ocp




def _manager(directory: str | pathlib.Path, max_to_keep: int | None = 3, create: bool = True):
    directory = pathlib.Path(directory).absolute()
    opts = ocp.CheckpointManagerOptions(max_to_keep=max_to_keep, create=create)
    return ocp.CheckpointManager(directory, options=opts)


def save(directory: str | pathlib.Path, step: int, state: Any, *, max_to_keep: int | None = 3) -> None:
    """Saves ``state`` as checkpoint ``step`` in ``directory`` (blocking until written)."""
    with _manager(directory, max_to_keep) as mngr:
        mngr.save(int(step), args=ocp.args.StandardSave(state), force=True)
        mngr.wait_until_finished()


def latest_step(directory: str | pathlib.Path) -> int | None:
    """The newest checkpoint step in ``directory``, or ``None`` when it holds none."""
    directory = pathlib.Path(directory)
    if not directory.is_dir():
        return None
    with _manager(directory, create=False) as mngr:
        return mngr.latest_step()


def restore(directory: str | pathlib.Path, like: Any, step: int | None = None) -> tuple[int, Any]:
    """Restores checkpoint ``step`` (default: the newest) with the structure of ``like``.

    Args:
      directory: the checkpoints folder.
      like: a state pytree (arrays or ShapeDtypeStructs) of the expected structure.
      step: which checkpoint; default the newest.

    Returns:
      ``(step, state)``. The state's arrays are uncommitted, like those a fresh ``init`` returns.
      Orbax hands back arrays committed to a device, and those lower to another program
      (``jit(...).lower(state)``, as the CLI compiles its step ahead of time), so neither the
      in-memory nor the persistent compilation cache would hit: a resumed run compiled its step
      again (71.6 s against 0.004 s for the tests' tiny CLI run, 2026-12-16, 2-core CPU).

    Raises:
      CheckpointError: no checkpoint there, or it does not match ``like``.
    """
    directory = pathlib.Path(directory)
    step = latest_step(directory) if step is None else step
    if step is None:
        raise CheckpointError(f"no checkpoint found in {directory}")
    # Each leaf restored onto this process's default device, whatever the devices that saved it (a
    # run trained on a GPU restores on a CPU): without a sharding, orbax asks for the saving topology.
    here = jax.sharding.SingleDeviceSharding(jax.devices()[0])
    abstract = jax.tree.map(lambda x: _placed(ocp.utils.to_shape_dtype_struct(x), here), like)
    try:
        with _manager(directory, create=False) as mngr:
            state = mngr.restore(int(step), args=ocp.args.StandardRestore(abstract))
    except Exception as e:  # orbax raises several types for unreadable or mismatched trees
        text = str(e)
        if "Structure mismatch" in text or "not found in" in text:  # orbax appends the whole tree: keep the gist
            text = text.split(" Expected identical structures.")[0] + (
                " (the checkpoint's state has other fields than this version of ganmpc-jax writes: a run "
                "from another version? Rerun it with this one.)")
        raise CheckpointError(f"cannot restore checkpoint {step} from {directory}: {type(e).__name__}: "
                              f"{text[:600]}") from None
    return int(step), jax.tree.map(_uncommitted, state)


def _placed(x: Any, sharding) -> Any:
    """A ``jax.ShapeDtypeStruct`` leaf given ``sharding`` (other leaves unchanged)."""
    if isinstance(x, jax.ShapeDtypeStruct):
        return jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=sharding)
    return x


def _uncommitted(x: Any) -> Any:
    """``x`` as an uncommitted array on the default device (non-arrays and typed keys unchanged)."""
    if not isinstance(x, jax.Array) or jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
        return x
    return jnp.asarray(np.asarray(x))
