"""Shared test setup: a persistent compilation cache for this session, and small demonstrations.

Several tests compile the same programs (the CLI and the library paths, a run and its resume);
the cache makes every compile after the first one cheap. pytest-xdist's workers (pyproject's
addopts) inherit the controller's cache folder through GANMPC_TEST_JAX_CACHE, so they share it.

The suite's time is compiling, not running, tiny programs: XLA's backend (LLVM) optimisation is
turned down for it (`--xla_backend_optimization_level=0`: tests/test_sweep.py 179 -> 123 s, run back to
back on one core; bench_notes/session9). Most tests compare results computed within one setting; those that
compare with figures made at the default level (the shipped experts' recorded returns, the
dm_control parity) pass with it within their tolerances. Set XLA_FLAGS yourself to override.
"""

import os
import tempfile

# Headless rendering (tests/test_cli.py's render test): MuJoCo reads this when it is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

if "xla_backend_optimization_level" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " --xla_backend_optimization_level=0").strip()

import jax
import pytest

_CACHE = os.environ.get("GANMPC_TEST_JAX_CACHE") or tempfile.mkdtemp(prefix="ganmpc-jax-cache-")
os.environ["GANMPC_TEST_JAX_CACHE"] = _CACHE  # xdist workers, started after this, use the same folder
os.environ["GANMPC_JAX_CACHE"] = _CACHE  # the CLI's own cache (cli.main in tests) is this one too
jax.config.update("jax_compilation_cache_dir", _CACHE)
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


def record_test_demos(path, task="pendulum", num_episodes=4, num_steps=40, seed=0):
    """Records a small demonstration file with a fixed smooth feedback policy (not an expert).

    Tests of the training machinery need real transitions of the task, not a good demonstrator.
    """
    from ganmpc_jax import demos, envs, recording

    env = envs.make(task)
    arrays = recording.record(env, recording.feedback_policy(env), num_episodes=num_episodes, seed=seed,
                            num_steps=num_steps)
    return demos.save(path, arrays, dict(task=task, physics={}, algorithm="fixed-feedback-test-policy", seed=seed))


@pytest.fixture(scope="session")
def pendulum_demo_file(tmp_path_factory):
    return record_test_demos(tmp_path_factory.mktemp("demos") / "pendulum.npz")
