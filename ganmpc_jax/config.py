"""Run settings: static shapes and loop lengths (:class:`TrainConfig`) apart from traced values
(:class:`HParams`), the paper's per-task defaults (``configs/*.json``) and presets.

``TrainConfig`` is hashable and static under ``jit``: changing it recompiles. ``HParams`` is a pytree
of scalars passed as a traced argument, so ``jax.vmap(train, in_axes=(0, None, 0, None))`` sweeps
learning rates or loss weights in one compile. The JAX-free part (``TrainConfig``, presets, the
paper's settings) lives in :mod:`ganmpc_jax.settings` and is re-exported here.

Values the paper's hyperparameter table (Table A.4) gives are marked "paper"; every other default
is our choice, explained beside it and in BENCHMARKS.md.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

import jax
import numpy as np
from flax import struct

from ganmpc_jax.settings import (ALGOS, CHOICES, HPARAM_KEYS, PRESETS, PRESETS_WITHOUT_OURS, STATIC_KEYS,
                                 TASKS, HParamsSpec, TrainConfig, check_physics, expert_settings, our_settings,
                                 paper_settings, paper_table, paper_table_note, physics_revision,
                                 physics_spec, physics_today)

__all__ = ["ALGOS", "CHOICES", "HPARAM_KEYS", "PRESETS", "PRESETS_WITHOUT_OURS", "STATIC_KEYS", "TASKS", "HParams",
           "HParamsSpec", "TrainConfig", "check_physics", "expert_settings", "our_settings", "paper_settings",
           "paper_table", "paper_table_note", "physics_revision", "physics_spec", "physics_today", "recorded_hparams", "resolve"]


@struct.dataclass
class HParams(HParamsSpec):
    """Traced hyperparameters: :class:`~ganmpc_jax.settings.HParamsSpec` as a pytree (each value a
    float scalar or array; batch them with a leading axis to sweep). Fields, defaults and their
    meaning are documented on ``HParamsSpec``."""

    def validate(self) -> "HParams":
        """Checks concrete values: finite, learning rates > 0, polyak in [0, 1). Returns self."""
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            try:
                arr = np.asarray(v, dtype=np.float64)
            except (TypeError, jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError):
                continue  # traced inside a transformation: nothing concrete to check
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"hyperparameter {f.name} must be finite, got {v!r}")
            if f.name.startswith("lr") and not np.all(arr > 0):
                raise ValueError(f"hyperparameter {f.name} must be > 0, got {v!r}")
            if f.name == "polyak" and not np.all((arr >= 0) & (arr < 1)):
                raise ValueError(f"hyperparameter polyak must be in [0, 1), got {v!r}")
            if f.name in ("clip", "r1", "gamma", "action_weight", "alpha_lr_scale") and not np.all(arr >= 0):
                raise ValueError(f"hyperparameter {f.name} must be >= 0, got {v!r}")
        return self

    def to_dict(self) -> dict:
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}


def recorded_hparams(recorded: Mapping[str, Any] | None) -> dict | None:
    """A stored ``hparams`` dict (a run's ``config.json``, a table record) with every field added to
    :class:`HParams` since it was written at its default, which keeps the behaviour the run had
    (e.g. ``alpha_lr_scale`` 1); ``None`` stays ``None``. For comparing a stored run with a command's
    settings: a new field's default does not make every earlier run "other settings"."""
    if recorded is None:
        return None
    return {**HParams().to_dict(), **recorded}


def resolve(task: str, algo: str = "gan-mpc", preset: str = "paper",
            overrides: Mapping[str, Any] | None = None,
            physics: Mapping[str, Any] | None = None) -> tuple[TrainConfig, HParams]:
    """Paper defaults of ``task``, then our measured choices for it (``configs/<task>.json``'s
    ``ours``, with those for the imitator's ``physics``, :func:`our_settings`; ``None``: the
    demonstrator's body; left out under a preset in ``PRESETS_WITHOUT_OURS``, i.e.
    ``paper-literal``), then ``preset``, then ``overrides`` (static or traced keys).

    Raises:
      ValueError: for an unknown preset or key, or a value out of range, naming it.
    """
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {list(PRESETS)}, got {preset!r}")
    merged: dict[str, Any] = dict(paper_settings(task))
    if preset not in PRESETS_WITHOUT_OURS:
        merged.update(our_settings(task, physics))
    merged.update(PRESETS[preset])
    merged.update(overrides or {})
    unknown = set(merged) - set(STATIC_KEYS) - set(HPARAM_KEYS) - {"task", "algo"}
    if unknown:
        raise ValueError(f"unknown setting(s) {sorted(unknown)}; allowed: {sorted(STATIC_KEYS + HPARAM_KEYS)}")
    static = {k: (tuple(v) if isinstance(v, list) else v) for k, v in merged.items() if k in STATIC_KEYS}
    static.update(task=task, algo=algo)
    hp = {k: float(v) for k, v in merged.items() if k in HPARAM_KEYS}
    for k, v in hp.items():
        if not math.isfinite(v):
            raise ValueError(f"hyperparameter {k} must be finite, got {v!r}")
    return TrainConfig(**static), HParams(**hp).validate()
