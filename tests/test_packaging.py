"""The installed package exposes `ganmpc_jax.envs` and never a generic top-level `envs` module."""

import importlib.util
import os
import pathlib

import pytest


def test_envs_is_a_subpackage_not_a_top_level_module():
    import ganmpc_jax.envs

    assert ganmpc_jax.envs.__name__ == "ganmpc_jax.envs"
    spec = importlib.util.find_spec("envs")
    if spec is not None:
        # From the repo root the source folder itself is importable; an installed copy must not be.
        origin = pathlib.Path(spec.origin or "").resolve()
        repo_envs = pathlib.Path(__file__).resolve().parent.parent / "envs"
        assert origin.parent == repo_envs, f"a top-level `envs` module is installed at {origin}"


@pytest.mark.skipif(not os.environ.get("GANMPC_WHEEL_CHECK"), reason="only from an installed wheel")
def test_wheel_ships_package_data():
    import ganmpc_jax

    root = pathlib.Path(ganmpc_jax.__file__).parent
    assert "site-packages" in str(root), f"testing a source tree at {root}, not the wheel"
    assert (root / "py.typed").is_file()
    assert list((root / "configs").glob("*.json")), "the paper's configs are missing from the wheel"
    assert importlib.util.find_spec("envs") is None


def test_importing_the_library_prints_nothing_to_stdout():
    """mujoco.mjx prints 'Failed to import warp' to stdout without its optional backend; a library
    import (and so a command's output, e.g. a table's markdown) must not carry it."""
    import subprocess
    import sys

    code = "import ganmpc_jax.brax_compat, ganmpc_jax.envs, ganmpc_jax.train"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-500:]
    assert proc.stdout == "", proc.stdout
    assert "warp" not in proc.stderr, proc.stderr


def test_a_mujoco_that_mjx_cannot_read_is_named_at_import(monkeypatch):
    """mujoco 4.1 dropped MjModel.geom_solmix, which mujoco-mjx 3.x reads: one clear ImportError."""
    import importlib.metadata

    from ganmpc_jax.envs import base

    if not importlib.metadata.version("mujoco-mjx").startswith("3."):
        pytest.skip("the check is for mujoco-mjx 3.x")
    base._check_mujoco_pair()  # the installed pair is fine
    monkeypatch.setattr(base.mujoco, "MjModel", type("MjModel", (), {}))
    with pytest.raises(ImportError, match=r"mujoco>=4.0.1,<4.1"):
        base._check_mujoco_pair()
