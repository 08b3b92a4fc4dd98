"""Demonstrator plumbing: the brax compatibility shim, full resets, orbax save/load, recording."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ganmpc_jax import brax_compat, envs, experts, recording


def test_brax_compat_provides_device_put_replicated_only_inside():
    had = hasattr(jax, "device_put_replicated")
    with brax_compat.brax_compat():
        x = jax.device_put_replicated({"a": jnp.arange(3.0)}, jax.local_devices()[:1])
        assert x["a"].shape == (1, 3)
        np.testing.assert_array_equal(x["a"][0], np.arange(3.0))
    assert hasattr(jax, "device_put_replicated") == had


def test_full_reset_draws_new_initial_states():
    env = envs.make("pendulum")
    wrapped = brax_compat.full_reset_wrap(env, episode_length=3, action_repeat=1)
    state = jax.jit(wrapped.reset)(jax.random.split(jax.random.PRNGKey(0), 4))
    first = np.asarray(state.obs)
    step = jax.jit(wrapped.step)
    for _ in range(3):  # the third step ends the episode and resets
        state = step(state, jnp.zeros((4, 1)))
    after = np.asarray(state.obs)
    assert np.all(np.asarray(state.done) == 1)
    assert np.abs(after - first).max() > 1e-3  # not brax's cached first state
    # ... and they are draws of the task's initial distribution: unit-norm orientation.
    np.testing.assert_allclose(np.linalg.norm(after[:, :2], axis=1), 1.0, atol=1e-5)
    state = step(state, jnp.zeros((4, 1)))
    assert np.all(np.asarray(state.done) == 0)


def test_save_load_round_trip_and_record(tmp_path):
    env = envs.make("pendulum")
    config = dict(task="pendulum", algo="sac", hidden=[8, 8], normalize_observations=True,
                  observation_size=env.observation_size, action_size=env.action_size, action_repeat=2,
                  seed=0, training_steps=0)
    nets, _ = experts._networks(config)
    from brax.training.acme import running_statistics, specs

    norm = running_statistics.init_state(specs.Array((env.observation_size,), jnp.dtype("float32")))
    params = (norm, nets.policy_network.init(jax.random.PRNGKey(1)))
    expert = experts.Expert("pendulum", params, config)
    experts.save(tmp_path / "e", expert)
    back = experts.load(tmp_path / "e")
    obs = jnp.array([0.3, -0.9, 0.5])
    np.testing.assert_allclose(back.policy()(obs), expert.policy()(obs), rtol=1e-6)
    arrays = recording.record(env, back.policy(), num_episodes=2, seed=0, action_repeat=2, num_steps=6)
    assert arrays["obs"].shape == (2, 7, 3) and arrays["actions"].shape == (2, 6, 1)
    # The action is held for action_repeat steps.
    np.testing.assert_array_equal(arrays["actions"][:, 0], arrays["actions"][:, 1])
    with pytest.raises(FileNotFoundError, match="no expert"):
        experts.load(tmp_path / "missing")


def test_unknown_setting_is_refused():
    with pytest.raises(ValueError, match="unknown expert setting"):
        experts.train("pendulum", num_envz=3)


@pytest.mark.slow
def test_tiny_sac_run_stops_at_the_time_limit_and_keeps_its_checkpoint(tmp_path):
    """brax SAC at a tiny budget with a time limit already passed: it stops at the first
    evaluation that has a checkpoint (brax saves one before each evaluation after training
    starts), returns that checkpoint's policy, and says it stopped early."""
    from brax.training.agents.sac import checkpoint as sac_checkpoint

    seen = []
    tiny = dict(num_timesteps=4096, num_envs=8, batch_size=32, grad_updates_per_step=1, hidden=(16, 16))
    expert, info = experts.train("pendulum", seed=0, num_evals=4, time_limit=1e-3, checkpoint_dir=tmp_path / "ck",
                                 progress_fn=lambda step, m: seen.append((step, m["eval/episode_reward"])), **tiny)
    saved = sorted(p.name for p in (tmp_path / "ck").iterdir() if p.name.isdigit())
    assert info["stopped_early"] and len(saved) == 1 and len(seen) == 2  # the initial evaluation, then one
    step = int(saved[0])
    assert info["best_step"] == step == seen[-1][0] and info["best_return"] == pytest.approx(seen[-1][1])
    assert expert.config["training_steps"] == step and expert.config["settings"]["q_layer_norm"] is True
    # The returned policy is the checkpoint's, and it survives our save/load.
    norm, policy_params = sac_checkpoint.load(tmp_path / "ck" / saved[0])
    obs = jnp.array([0.3, -0.9, 0.5])
    ref = experts.Expert("pendulum", (norm, policy_params), expert.config).policy()(obs)
    np.testing.assert_allclose(expert.policy()(obs), ref, rtol=1e-6)
    experts.save(tmp_path / "e", expert)
    np.testing.assert_allclose(experts.load(tmp_path / "e").policy()(obs), ref, rtol=1e-6)
