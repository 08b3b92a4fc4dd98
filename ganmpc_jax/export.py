"""Demonstrations written as a Minari dataset, the offline-RL interchange format.

Each demonstration becomes one Minari episode: ``observations (T+1, n)``, ``actions (T, m)``,
``rewards (T,)``, ``terminations`` all False and ``truncations`` True at the last step (the
episodes end at the time limit), and ``infos`` holding MuJoCo's ``qpos``/``qvel`` per step. The
spaces are Box spaces of the task (actions in ``[-1, 1]``); the demonstrator's metadata goes into
the dataset's description. Needs the optional extra: ``pip install "ganmpc-jax[minari]"``.

    >>> from ganmpc_jax import demos, export
    >>> ds = export.to_minari(demos.load("pendulum"), "ganmpc/pendulum-swingup-sac-v0", root="minari")
"""

from __future__ import annotations

import contextlib
import json
import os
import pathlib

import numpy as np

__all__ = ["to_minari"]


def to_minari(demos, dataset_id: str, *, root: str | os.PathLike | None = None, author: str = "ganmpc-jax"):
    """Writes ``demos`` (a :class:`ganmpc_jax.demos.Demos`) as the Minari dataset ``dataset_id``.

    Args:
      demos: the demonstrations.
      dataset_id: Minari's ``(namespace/)(env_name-)dataset_name-v(version)``.
      root: Minari's datasets folder (``MINARI_DATASETS_PATH`` is set to it for this call only and
        restored after); default Minari's own.
      author: recorded in the dataset.

    Returns:
      The ``minari.MinariDataset``.

    Raises:
      ImportError: with the install command, when Minari is not installed.
      ValueError: for a ``dataset_id`` that already exists (nothing is overwritten).
    """
    try:
        import gymnasium as gym
        import minari
        from minari.data_collector import EpisodeBuffer
    except ImportError as e:
        raise ImportError(f"Minari export needs the optional extra: pip install \"ganmpc-jax[minari]\" ({e})") from None
    if root is not None:
        pathlib.Path(root).mkdir(parents=True, exist_ok=True)
    with _datasets_path(root):
        if dataset_id in minari.list_local_datasets():
            raise ValueError(f"Minari dataset {dataset_id!r} already exists in {os.environ.get('MINARI_DATASETS_PATH', '~/.minari')}")
        n, m = demos.obs.shape[-1], demos.actions.shape[-1]
        obs_space = gym.spaces.Box(-np.inf, np.inf, (n,), np.float32)
        act_space = gym.spaces.Box(-1.0, 1.0, (m,), np.float32)
        buffer = []
        for i in range(demos.num_demos):
            T = demos.actions.shape[1]
            trunc = np.zeros(T, bool)
            trunc[-1] = True
            buffer.append(EpisodeBuffer(id=i, observations=demos.obs[i], actions=demos.actions[i],
                                        rewards=demos.rewards[i], terminations=np.zeros(T, bool), truncations=trunc,
                                        infos={"qpos": demos.qpos[i], "qvel": demos.qvel[i]}))
        meta = {k: v for k, v in demos.metadata.items() if k not in ("returns",)}
        return minari.create_dataset_from_buffers(
            dataset_id=dataset_id, buffer=buffer, observation_space=obs_space, action_space=act_space,
            algorithm_name=str(demos.metadata.get("algorithm", "unknown")), author=author,
            description=f"ganmpc-jax demonstrations of dm_control {demos.metadata.get('task')}: " + json.dumps(meta, sort_keys=True),
        )


@contextlib.contextmanager
def _datasets_path(root):
    """Minari reads its folder from ``MINARI_DATASETS_PATH``: set it to ``root`` (if given) for the
    block only, leaving the caller's environment as it was."""
    if root is None:
        yield
        return
    before = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(pathlib.Path(root).absolute())
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = before
