"""Demonstrations: the on-disk format, loading with validation, and saving.

A demonstration set for one task is two files side by side:

``{name}.npz``
    float32 arrays, N demonstrations of T steps each:

    ========  ====================  ==============================================
    obs       (N, T+1, obs_dim)     ``obs[:, t]`` is the observation in which
                                    ``actions[:, t]`` was taken
    actions   (N, T, act_dim)       in [-1, 1]
    rewards   (N, T)                ``rewards[:, t]`` is the reward of that action
    qpos      (N, T+1, nq)          MuJoCo physics state at each observation
    qvel      (N, T+1, nv)
    ========  ====================  ==============================================

``{name}.json``
    metadata: ``task``, ``physics`` (the demonstrator's multipliers), ``algorithm``,
    ``seed``, ``training_steps``, ``returns`` (per demonstration), ``versions`` of the
    packages that made it, ``action_repeat``, ``format_version`` and ``sha256`` of the npz
    file, which :func:`load` checks.

The shipped sets live in the package (``ganmpc_jax/data``), so that ``ganmpc-jax train``
works right after ``pip install``.
"""

from __future__ import annotations

from ganmpc_jax.errors import DemoError  # noqa: F401  (re-exported: demos.DemoError)

import dataclasses
import hashlib
import importlib.resources
import json
import os
import pathlib
from typing import Any, Mapping

import numpy as np

FORMAT_VERSION = 1
FIELDS = ("obs", "actions", "rewards", "qpos", "qvel")
DATA_DIR = pathlib.Path(str(importlib.resources.files("ganmpc_jax.data")))  # the installed package data




@dataclasses.dataclass(frozen=True)
class Demos:
    """A validated set of demonstrations (NumPy arrays, float32). Shapes: see the module doc."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    metadata: dict

    @property
    def num_demos(self) -> int:
        return self.obs.shape[0]

    @property
    def num_steps(self) -> int:
        return self.actions.shape[1]

    @property
    def returns(self) -> np.ndarray:
        """(N,) undiscounted return of each demonstration."""
        return self.rewards.sum(axis=1)

    def take(self, num_demos: int | None = None, num_steps: int | None = None) -> "Demos":
        """The first ``num_demos`` demonstrations, each cut to its first ``num_steps`` steps."""
        n = self.num_demos if num_demos is None else num_demos
        t = self.num_steps if num_steps is None else num_steps
        if not 1 <= n <= self.num_demos:
            raise ValueError(f"num_demos must be in [1, {self.num_demos}], got {n}")
        if not 1 <= t <= self.num_steps:
            raise ValueError(f"num_steps must be in [1, {self.num_steps}], got {t}")
        return Demos(self.obs[:n, : t + 1], self.actions[:n, :t], self.rewards[:n, :t],
                     self.qpos[:n, : t + 1], self.qvel[:n, : t + 1], dict(self.metadata))


def _sha256(path: pathlib.Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def default_path(task: str) -> pathlib.Path:
    """The shipped demonstration file of ``task`` (``.npz``; its ``.json`` lies beside it)."""
    return DATA_DIR / f"{task}.npz"


def validate(arrays: Mapping[str, np.ndarray], where: str = "demonstrations") -> None:
    """Checks field presence, ranks, mutually consistent shapes and finiteness.

    Raises:
      DemoError: naming the field and what was expected.
    """
    missing = [k for k in FIELDS if k not in arrays]
    if missing:
        raise DemoError(f"{where}: missing field(s) {missing}; a demo file holds {list(FIELDS)}")
    obs, act, rew, qpos, qvel = (np.asarray(arrays[k]) for k in FIELDS)
    ranks = {"obs": 3, "actions": 3, "rewards": 2, "qpos": 3, "qvel": 3}
    for k, r in ranks.items():
        if np.asarray(arrays[k]).ndim != r:
            raise DemoError(f"{where}: '{k}' must have {r} dimensions, got shape {np.shape(arrays[k])}")
    n, t1 = obs.shape[:2]
    t = t1 - 1
    expect = {"actions": (n, t), "rewards": (n, t), "qpos": (n, t1), "qvel": (n, t1)}
    for k, lead in expect.items():
        if np.asarray(arrays[k]).shape[:2] != lead:
            raise DemoError(f"{where}: '{k}' has shape {np.shape(arrays[k])}, expected leading axes "
                            f"{lead} to match obs {obs.shape} (N, T+1, obs_dim)")
    if n < 1 or t < 1:
        raise DemoError(f"{where}: needs at least one demonstration of one step, got obs {obs.shape}")
    for k in FIELDS:
        if not np.all(np.isfinite(arrays[k])):
            raise DemoError(f"{where}: '{k}' holds NaN or infinite values")
    if np.any(np.abs(act) > 1.0 + 1e-6):
        raise DemoError(f"{where}: 'actions' must lie in [-1, 1], found max |a| = {np.abs(act).max():.3g}")


def save(path: str | os.PathLike, arrays: Mapping[str, np.ndarray], metadata: Mapping[str, Any]) -> pathlib.Path:
    """Writes ``path`` (.npz) and its JSON sidecar, atomically (temporary files, then rename).

    Returns:
      The npz path.
    """
    path = pathlib.Path(path).with_suffix(".npz")
    data = {k: np.asarray(arrays[k], np.float32) for k in FIELDS}
    validate(data, str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, **data)
    meta = dict(metadata)
    meta.update(format_version=FORMAT_VERSION, sha256=_sha256(tmp),
                num_demos=int(data["obs"].shape[0]), num_steps=int(data["actions"].shape[1]),
                returns=[float(r) for r in data["rewards"].sum(axis=1)])
    side = path.with_suffix(".json")
    side_tmp = side.with_name(side.name + ".tmp")
    side_tmp.write_text(json.dumps(meta, indent=1, sort_keys=True))
    os.replace(tmp, path)
    os.replace(side_tmp, side)
    return path


def load(task: str | None = None, path: str | os.PathLike | None = None) -> Demos:
    """Loads and validates a demonstration set.

    Args:
      task: a task name; loads the shipped set of that task unless ``path`` is given.
      path: an explicit ``.npz`` path. Its ``.json`` sidecar (written by :func:`save`), if it lies
        beside it, is checked (format version, sha256); without one, the metadata that the
        arrays determine (counts, returns, checksum) is derived and the rest is ``"unknown"``.

    Returns:
      :class:`Demos` with float32 arrays.

    Raises:
      DemoError: for a missing file, a checksum mismatch, a file NumPy cannot read, or bad
        shapes / non-finite values; the message names the file.
    """
    shipped = path is None
    if path is None:
        if task is None:
            raise ValueError("load() needs a task or a path")
        path = default_path(task)
    path = pathlib.Path(path)
    side = path.with_suffix(".json")
    if not path.is_file():
        if shipped:
            hint = (f" (no demonstrations are shipped for {task}: record them with `ganmpc-jax demos "
                    f"--task {task} --expert DIR`)")
        else:
            hint = " (give an existing .npz; see the README's demonstration format)"
        raise DemoError(f"demo file not found: {path}{hint}")
    if side.is_file():
        try:
            meta = json.loads(side.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise DemoError(f"corrupt metadata file {side}: {e}") from None
        if meta.get("format_version") != FORMAT_VERSION:
            raise DemoError(f"{side}: format_version {meta.get('format_version')!r}, this library reads {FORMAT_VERSION}")
        digest = _sha256(path)
        if meta.get("sha256") != digest:
            raise DemoError(f"corrupt demo file {path}: sha256 {digest[:12]}... does not match "
                            f"{str(meta.get('sha256'))[:12]}... recorded in {side.name}")
    elif shipped:
        raise DemoError(f"metadata file not found beside the shipped {path}: expected {side} (reinstall the package)")
    else:
        meta = None  # a user's own file without a sidecar: derive what can be derived below
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except Exception as e:  # zipfile.BadZipFile, ValueError, OSError...
        with open(path, "rb") as f:
            magic = f.read(4)
        if magic not in (b"PK\x03\x04", b"PK\x05\x06"):  # what every .npz (a zip archive) starts with
            raise DemoError(f"corrupt demo file {path}: not a NumPy .npz archive (it starts with {magic!r}, a zip "
                            "archive with b'PK\\x03\\x04'); see the README's demonstration format") from None
        raise DemoError(f"corrupt demo file {path}: {type(e).__name__}: {e}") from None
    validate(arrays, str(path))
    if meta is None:
        rewards = np.asarray(arrays["rewards"], np.float64)
        meta = dict(task=task, physics="unknown", algorithm="unknown", seed="unknown",
                    training_steps="unknown", versions="unknown", sidecar=False,
                    format_version=FORMAT_VERSION, sha256=_sha256(path),
                    num_demos=int(rewards.shape[0]), num_steps=int(rewards.shape[1]),
                    returns=[float(r) for r in rewards.sum(axis=1)])
    if task is not None and meta.get("task") not in (None, task):
        raise DemoError(f"{path} holds demonstrations of task {meta.get('task')!r}, not {task!r}")
    return Demos(*(np.asarray(arrays[k], np.float32) for k in FIELDS), metadata=meta)
