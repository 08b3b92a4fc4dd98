"""The demonstration format: round trip, validation, and clear errors for missing or corrupt files;
the shipped demonstrations (when present) are real transitions of their task."""

import json
import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ganmpc_jax import demos, envs


def _arrays(n=3, t=5, o=3, m=1, nq=1, nv=1, seed=0):
    r = np.random.default_rng(seed)
    return dict(obs=r.normal(size=(n, t + 1, o)), actions=r.uniform(-1, 1, (n, t, m)),
                rewards=r.uniform(0, 1, (n, t)), qpos=r.normal(size=(n, t + 1, nq)),
                qvel=r.normal(size=(n, t + 1, nv)))


def test_round_trip_and_metadata(tmp_path):
    a = _arrays()
    path = demos.save(tmp_path / "x.npz", a, dict(task="pendulum", algorithm="test"))
    d = demos.load(path=path)
    assert d.obs.dtype == np.float32 and d.obs.shape == (3, 6, 3)
    np.testing.assert_allclose(d.actions, a["actions"], rtol=1e-6)
    np.testing.assert_allclose(d.returns, a["rewards"].sum(1), rtol=1e-5)
    assert d.metadata["num_demos"] == 3 and d.metadata["num_steps"] == 5
    cut = d.take(2, 3)
    assert cut.obs.shape == (2, 4, 3) and cut.actions.shape == (2, 3, 1) and cut.qvel.shape == (2, 4, 1)
    with pytest.raises(ValueError, match="num_steps"):
        d.take(1, 6)


def test_missing_file_names_the_path_and_the_fix(tmp_path, monkeypatch):
    # A user's own path: the path and the format, not a claim that nothing is shipped.
    with pytest.raises(demos.DemoError, match="not found.*cheetah.npz.*README") as e:
        demos.load("cheetah", tmp_path / "cheetah.npz")
    assert "shipped" not in str(e.value)
    # The shipped set missing (a broken install): how to record one.
    monkeypatch.setattr(demos, "DATA_DIR", tmp_path)
    with pytest.raises(demos.DemoError, match="not found.*ganmpc-jax demos --task cheetah --expert"):
        demos.load("cheetah")


def test_a_users_npz_without_sidecar_loads_with_derived_metadata(tmp_path):
    arrays = _arrays()
    path = tmp_path / "mine.npz"
    np.savez(path, **arrays)
    d = demos.load("pendulum", path)
    np.testing.assert_allclose(d.obs, arrays["obs"])
    meta = d.metadata
    assert meta["sidecar"] is False and meta["num_demos"] == 3 and meta["num_steps"] == 5
    np.testing.assert_allclose(meta["returns"], arrays["rewards"].sum(axis=1), rtol=1e-6)
    assert meta["algorithm"] == "unknown" and meta["task"] == "pendulum"
    # Still validated: a wrong shape is refused with the field named.
    np.savez(path, **dict(arrays, actions=arrays["actions"][:, :-1]))
    with pytest.raises(demos.DemoError, match="actions"):
        demos.load("pendulum", path)


def test_corrupt_file_is_caught_by_the_checksum(tmp_path):
    path = demos.save(tmp_path / "x.npz", _arrays(), dict(task="pendulum"))
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    path.write_bytes(bytes(raw))
    with pytest.raises(demos.DemoError, match="corrupt demo file.*sha256"):
        demos.load(path=path)


def test_a_file_that_is_no_npz_is_named_so(tmp_path):
    """Without a sidecar there is no checksum: a file that is not a zip archive (text, a bare .npy) is
    refused as such, not with NumPy's advice to unpickle it."""
    text, npy = tmp_path / "text.npz", tmp_path / "bare.npz"
    text.write_text("obs,actions\n1,2\n")
    with open(npy, "wb") as f:
        np.save(f, np.zeros(3))
    for path in (text, npy):
        with pytest.raises(demos.DemoError, match=f"corrupt demo file {path}: not a NumPy .npz archive"):
            demos.load("pendulum", path)


def test_corrupt_sidecar_and_wrong_task(tmp_path):
    path = demos.save(tmp_path / "x.npz", _arrays(), dict(task="pendulum"))
    with pytest.raises(demos.DemoError, match="holds demonstrations of task 'pendulum'"):
        demos.load("cartpole", path)
    path.with_suffix(".json").write_text("{not json")
    with pytest.raises(demos.DemoError, match="corrupt metadata"):
        demos.load(path=path)


@pytest.mark.parametrize("field, bad, needle", [
    ("actions", lambda a: a[:, :-1], "actions"),
    ("obs", lambda a: a[0], "'obs' must have 3 dimensions"),
    ("rewards", lambda a: np.where(np.arange(a.size).reshape(a.shape) == 0, np.nan, a), "NaN"),
    ("actions", lambda a: a * 3, r"\[-1, 1\]"),
])
def test_bad_arrays_are_refused_before_writing(tmp_path, field, bad, needle):
    a = _arrays()
    a[field] = bad(a[field])
    with pytest.raises(demos.DemoError, match=needle):
        demos.save(tmp_path / "x.npz", a, {})
    assert not (tmp_path / "x.npz").exists()


SHIPPED = [t for t in envs.TASKS if demos.default_path(t).is_file()]


def _slow_for(tasks, heavy=("cheetah",)):
    """``tasks`` as parameters, those in ``heavy`` marked slow (run with -m slow). The cheetah's MJX
    compile is the heavy part; cartpole's twin of a pendulum check can be too (~35 s)."""
    return [pytest.param(t, marks=pytest.mark.slow) if t in heavy else t for t in tasks]


@pytest.mark.skipif(not SHIPPED, reason="no demonstrations shipped yet")
@pytest.mark.parametrize("task", _slow_for(SHIPPED))
def test_shipped_demos_are_real_transitions(task):
    """From recorded qpos/qvel, the recorded action gives the recorded reward and next state."""
    d = demos.load(task)
    assert d.num_demos >= 50 and d.num_steps == 1000
    env = envs.make(task)
    r = np.random.default_rng(0)
    i = r.integers(0, d.num_demos, 16)
    t = r.integers(0, d.num_steps, 16)

    def one(qpos, qvel, action):
        nxt = env.step(env.reset_to(qpos, qvel), action)
        return nxt.pipeline_state.qpos, nxt.pipeline_state.qvel, nxt.obs, nxt.reward

    qpos, qvel, obs, rew = jax.jit(jax.vmap(one))(d.qpos[i, t], d.qvel[i, t], d.actions[i, t])
    tol = 2e-3 if task == "cheetah" else 1e-4
    np.testing.assert_allclose(np.asarray(obs), d.obs[i, t + 1], atol=tol * 10, rtol=tol)
    np.testing.assert_allclose(np.asarray(rew), d.rewards[i, t], atol=tol * 10)
    np.testing.assert_allclose(np.asarray(qpos), d.qpos[i, t + 1], atol=tol * 10, rtol=tol)
    # The recorded observation is the env's observation of the recorded physics state.
    o = jax.jit(jax.vmap(lambda q, v: env.reset_to(q, v).obs))(d.qpos[i, t], d.qvel[i, t])
    np.testing.assert_allclose(np.asarray(o), d.obs[i, t], atol=1e-5)
    meta = d.metadata
    for key in ("task", "physics", "algorithm", "seed", "training_steps", "returns", "versions"):
        assert key in meta, key
    assert json.dumps(meta)


SHIPPED_EXPERTS = [t for t in SHIPPED if (__import__("ganmpc_jax.experts").experts.shipped_path(t) / "expert.json").is_file()]


@pytest.mark.skipif(not SHIPPED_EXPERTS, reason="no demonstrator shipped yet")
@pytest.mark.parametrize("task", _slow_for(SHIPPED_EXPERTS, heavy=("cheetah", "cartpole")))
def test_shipped_expert_reproduces_a_recorded_return(task):
    from ganmpc_jax import experts

    d = demos.load(task)
    expert = experts.load(experts.shipped_path(task))
    env = envs.make(task)
    policy, repeat = expert.policy(), expert.config["action_repeat"]

    def episode(qpos, qvel):
        def step(carry, t):
            state, held, total = carry
            action = jnp.where(t % repeat == 0, policy(state.obs), held)
            state = env.step(state, action)
            return (state, action, total + state.reward), None

        init = (env.reset_to(qpos, qvel), jnp.zeros(env.action_size), jnp.float32(0))
        return jax.lax.scan(step, init, jnp.arange(d.num_steps))[0][2]

    total = float(jax.jit(episode)(d.qpos[0, 0], d.qvel[0, 0]))
    assert abs(total - d.returns[0]) <= 0.01 * abs(d.returns[0]) + 1.0, (total, d.returns[0])
    thresholds = {"cartpole": 990.0, "pendulum": 800.0, "cheetah": 800.0}
    assert d.returns.mean() >= thresholds[task]


def test_minari_export_round_trip(tmp_path, capsys, monkeypatch):
    """`ganmpc-jax export`: every demonstration becomes one Minari episode with its arrays intact."""
    pytest.importorskip("minari")
    from ganmpc_jax import cli

    monkeypatch.delenv("MINARI_DATASETS_PATH", raising=False)
    path = demos.save(tmp_path / "x.npz", _arrays(n=3, t=5), dict(task="pendulum", algorithm="sac"))
    assert cli.main(["export", "--task", "pendulum", "--demos", str(path), "--dataset-id", "test/pend-v0",
                     "--out", str(tmp_path / "minari")]) == 0
    assert "3 episodes, 15 steps" in capsys.readouterr().out
    assert "MINARI_DATASETS_PATH" not in os.environ  # the caller's environment is left as it was
    import minari

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    ds = minari.load_dataset("test/pend-v0")
    d = demos.load("pendulum", path)
    for i, ep in enumerate(ds.iterate_episodes()):
        np.testing.assert_allclose(ep.observations, d.obs[i])
        np.testing.assert_allclose(ep.actions, d.actions[i])
        np.testing.assert_allclose(ep.rewards, d.rewards[i])
        np.testing.assert_allclose(ep.infos["qpos"], d.qpos[i])
        assert ep.truncations[-1] and not ep.terminations.any()
    # A second export to the same id is refused; nothing is overwritten.
    assert cli.main(["export", "--task", "pendulum", "--demos", str(path), "--dataset-id", "test/pend-v0",
                     "--out", str(tmp_path / "minari")]) == 2
    assert "already exists" in capsys.readouterr().err
