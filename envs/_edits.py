"""Host-side model edits shared by the tasks."""

from __future__ import annotations

import mujoco

__all__ = ["scale_body_mass", "obj_id"]


def obj_id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    """The id of the named object; raises ``KeyError`` if the model has none."""
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        raise KeyError(f"model {model!r} has no {obj.name} named {name!r}")
    return i


def scale_body_mass(model: mujoco.MjModel, body: str, factor: float) -> None:
    """Multiplies a body's mass and its inertia by ``factor`` (in place; ``mj_setConst`` after)."""
    i = obj_id(model, mujoco.mjtObj.mjOBJ_BODY, body)
    model.body_mass[i] *= factor
    model.body_inertia[i] *= factor
