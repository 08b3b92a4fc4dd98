"""The versions of the packages a result depends on, recorded beside every run, sweep and table."""

from __future__ import annotations

import importlib.metadata

__all__ = ["PACKAGES", "versions"]

PACKAGES = ("jax", "jaxlib", "flax", "optax", "mujoco", "mujoco-mjx", "dm-control", "brax", "orbax-checkpoint")


def versions() -> dict:
    """``{package: version}`` of :data:`PACKAGES` that are installed (imports none of them)."""
    out = {}
    for pkg in PACKAGES:
        try:
            out[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            pass
    return out
