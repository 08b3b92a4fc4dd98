"""Algorithm 1 end to end at tiny sizes: finite metrics, a learning discriminator, vmap over seeds
equal to separate runs, and the baselines' losses wired in."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ganmpc_jax import config as config_lib, demos, envs, losses
from ganmpc_jax.agent import make_models
from ganmpc_jax.train import compiled, demo_data, dynamics_error, train

TINY = dict(num_demos=4, traj_len=20, n_pre=1, n_dyn=1, n_mpc=2, horizon=3, gen_len=3, batch_size=4,
            dyn_hidden=(16, 16), cost_hidden=(16, 16), policy_hidden=(16,), next_state_hidden=(16,),
            disc_hidden=8, ilqr_iterations=2, bc_epochs=1, ns_epochs=1, eval_episodes=2, eval_len=10)


@pytest.fixture(scope="module")
def setup(pendulum_demo_file):
    cfg, hp = config_lib.resolve("pendulum", "gan-mpc", "smoke", dict(TINY, lr=1e-3))
    models = make_models(cfg)
    data = demo_data(demos.load("pendulum", pendulum_demo_file), cfg)
    physics = envs.physics_params("pendulum", pole_mass=2.0)
    return cfg, hp, models, data, physics


@pytest.fixture(scope="module")
def run(setup):
    """Two iterations through the jitted init and step (the CLI's path, so its compile is shared)."""
    cfg, hp, models, data, physics = setup
    fns = compiled(models)
    state = fns.init(jax.random.PRNGKey(0), hp, data)
    history = []
    for _ in range(cfg.n_mpc):
        state, metrics = fns.step(state, hp, physics, data)
        history.append(metrics)
    return fns, (state, jax.tree.map(lambda *xs: jnp.stack(xs), *history))


def test_two_iterations_give_finite_metrics_and_fill_the_replay_set(setup, run):
    cfg = setup[0]
    _, (state, metrics) = run
    assert int(state.iteration) == cfg.n_mpc
    assert int(state.buffer_count) == cfg.n_mpc * cfg.k_rollouts
    for name in ("rollout_return", "dyn_loss", "dyn_heldout", "dyn_heldout_h", "dyn_fitted",
                 "dyn_fitted_h", "disc_loss", "disc_r1",
                 "gen_loss", "cost_alpha"):
        assert metrics[name].shape == (cfg.n_mpc,), name
        assert np.all(np.isfinite(metrics[name])), (name, metrics[name])
    # The replay set holds real env transitions: no row of zeros left in the filled part.
    assert np.all(np.abs(np.asarray(state.buffer_obs)).sum(axis=-1) > 0)
    # The generator moved away from its initialisation (init_state draws it with the 7th key).
    fresh = setup[2].cost.init(jax.random.split(jax.random.PRNGKey(0), 9)[6])
    moved = jax.tree.map(lambda a, b: float(jnp.max(jnp.abs(a - b))), fresh, state.cost)
    assert max(jax.tree.leaves(moved)) > 0


def test_dynamics_error_is_zero_on_the_models_own_rollouts_and_sees_a_late_gap(setup, run):
    """Rollouts made by the model itself have no error (catches a step misaligned with its action);
    a gap at one state shows in the open-loop error only where a window ends on it."""
    models = setup[2]
    _, (state, _) = run
    m, L, H = state.buffer_actions.shape[-1], 12, 3
    actions = jax.random.uniform(jax.random.PRNGKey(3), (2, L, m), minval=-1.0, maxval=1.0)

    def step(x, u):
        x = models.dynamics.apply(state.dyn, x, u)
        return x, x

    x0 = jnp.tile(jnp.asarray(state.buffer_obs[0, 0]), (2, 1))
    _, xs = jax.lax.scan(step, x0, jnp.moveaxis(actions, 1, 0))
    obs = jnp.concatenate([x0[:, None], jnp.moveaxis(xs, 0, 1)], axis=1)  # (2, L+1, n)
    one, multi = dynamics_error(models.dynamics, state.dyn, obs, actions, H)
    assert float(one) < 1e-8 and float(multi) < 1e-5, (one, multi)
    off = obs.at[:, 2].add(1.0)  # not a window's last state (those are 3, 6, 9, 12)
    assert float(dynamics_error(models.dynamics, state.dyn, off, actions, H)[1]) < 1e-5
    one, multi = dynamics_error(models.dynamics, state.dyn, obs.at[:, 6].add(1.0), actions, H)
    assert float(one) > 0 and float(multi) > 0.1, (one, multi)


def test_dyn_fitted_is_the_fitted_models_error_on_the_iterations_own_episodes(setup, run):
    """dyn_fitted reads the model after the fit (the final state's, for the last iteration) on the
    episodes the iteration added; dyn_heldout read the same episodes before the fit."""
    cfg, _, models, _, _ = setup
    _, (state, metrics) = run
    count, K = int(state.buffer_count), cfg.k_rollouts
    obs, actions = state.buffer_obs[count - K:count], state.buffer_actions[count - K:count]
    one, multi = dynamics_error(models.dynamics, state.dyn, obs, actions, cfg.horizon)
    np.testing.assert_allclose([metrics["dyn_fitted"][-1], metrics["dyn_fitted_h"][-1]], [one, multi], rtol=1e-5)
    assert float(metrics["dyn_fitted"][-1]) != float(metrics["dyn_heldout"][-1])


def test_discriminator_loss_falls_on_fixed_data(setup, run):
    """Demonstrator windows against windows of the imitator's own env rollouts (heavier pole)."""
    cfg, hp, models, data, physics = setup
    _, (state, _) = run
    P = cfg.gen_len
    real = data.obs[:, :P]
    fake = state.buffer_obs[:, :P]
    batch = losses.DiscriminatorBatch(real, fake)
    opt = losses.make_optimizer(1e-2, 1.0)

    @jax.jit
    def fit(disc):
        def body(carry, _):
            disc, opt_state = carry
            (loss, _), g = jax.value_and_grad(losses.discriminator_loss, has_aux=True)(
                disc, batch, models.discriminator, 1.0)
            upd, opt_state = opt.update(g, opt_state, disc)
            return (jax.tree.map(lambda p, u: p + u, disc, upd), opt_state), loss
        return jax.lax.scan(body, (disc, opt.init(disc)), None, length=30)[1]

    curve = np.asarray(fit(state.disc))
    assert curve[-1] < curve[0] - 0.05, curve


@pytest.mark.slow
def test_vmap_of_train_over_seeds_equals_separate_runs(setup, run):
    """``jax.vmap(train)`` over two seeds equals init + steps run for each seed on its own."""
    cfg, hp, models, data, physics = setup
    fns, (state0, metrics0) = run
    state1 = fns.init(jax.random.PRNGKey(1), hp, data)
    hist = []
    for _ in range(cfg.n_mpc):
        state1, m = fns.step(state1, hp, physics, data)
        hist.append(m)
    metrics1 = jax.tree.map(lambda *xs: jnp.stack(xs), *hist)
    batched = jax.jit(jax.vmap(lambda k: train(k, models, hp, physics, data)))
    bstate, bmetrics = batched(jnp.stack([jax.random.PRNGKey(0), jax.random.PRNGKey(1)]))
    for i, (s, m) in enumerate([(state0, metrics0), (state1, metrics1)]):
        for k in m:
            np.testing.assert_allclose(bmetrics[k][i], m[k], rtol=2e-4, atol=2e-5, err_msg=k)
        # The learned cost's output layer starts near zero (cost_init_scale), so some of its
        # gradients are near Adam's eps and float32 reordering under vmap moves their steps by a
        # fraction of one step (lr 1e-3 x (1 - polyak) = 1e-4 here): compare to 2e-5.
        for a, b in zip(jax.tree.leaves(s.cost), jax.tree.leaves(jax.tree.map(lambda x: x[i], bstate.cost))):
            np.testing.assert_allclose(b, a, rtol=2e-4, atol=2e-5)
    assert not np.allclose(metrics0["rollout_return"], metrics1["rollout_return"]) or \
        not np.allclose(metrics0["dyn_loss"], metrics1["dyn_loss"])  # the seeds really differ


def test_hyperparameters_are_traced_not_static(setup, run):
    """A sweep over hyperparameters is one compile: HParams enters the step as data."""
    cfg, hp, models, data, physics = setup
    fns, (state, _) = run
    before = fns.step._cache_size()
    new, _ = fns.step(state, hp.replace(r1=2.0, polyak=0.5, gamma=3.0), physics, data)
    ref, _ = fns.step(state, hp, physics, data)
    assert fns.step._cache_size() == before
    diff = jax.tree.map(lambda a, b: float(jnp.max(jnp.abs(a - b))), ref.cost, new.cost)
    assert max(jax.tree.leaves(diff)) > 0  # the new values were used


def test_a_changed_learning_rate_between_steps_takes_effect(setup, run):
    """The rates in HParams are the ones used at each step, not those the optimiser state was
    initialised with (optax.inject_hyperparams keeps them in the state)."""
    cfg, hp, models, data, physics = setup
    fns, (state, _) = run

    def moved(h):
        new, _ = fns.step(state, h, physics, data)
        dc = max(jax.tree.leaves(jax.tree.map(lambda a, b: float(jnp.max(jnp.abs(a - b))), state.cost, new.cost)))
        dd = max(jax.tree.leaves(jax.tree.map(lambda a, b: float(jnp.max(jnp.abs(a - b))), state.dyn, new.dyn)))
        return dc, dd

    tiny_cost, tiny_dyn = moved(hp.replace(lr=1e-30, lr_dyn=1e-30))
    big_cost, big_dyn = moved(hp.replace(lr=1e-2, lr_dyn=1e-2))
    # Polyak mixing 0.9 old + 0.1 old rounds by at most a few float32 ulps of O(1) weights.
    assert tiny_cost < 1e-6 and tiny_dyn < 1e-12, (tiny_cost, tiny_dyn)
    assert big_cost > 1e-4 and big_dyn > 1e-4, (big_cost, big_dyn)


def test_the_cost_weight_takes_its_own_rate(setup, run):
    """``alpha_lr_scale`` scales the weight's step only: 0 keeps the weight where it was while the
    terminal net still moves; 10 moves it several times as far as 1 (Adam's step is ~lr whatever the
    gradient, so a rate of its own is the only way to give it room)."""
    cfg, hp, models, data, physics = setup
    fns, (state, _) = run

    def moved(scale):
        new, _ = fns.step(state, hp.replace(alpha_lr_scale=scale), physics, data)
        net = max(jax.tree.leaves(jax.tree.map(lambda a, b: float(jnp.max(jnp.abs(a - b))), state.cost.net, new.cost.net)))
        return abs(float(new.cost.alpha_logit - state.cost.alpha_logit)), net

    frozen, net0 = moved(0.0)
    one, net1 = moved(1.0)
    ten, _ = moved(10.0)
    assert frozen == 0.0 and net0 > 0, (frozen, net0)
    assert one > 0 and ten > 5 * one, (one, ten)
    with pytest.raises(ValueError, match="alpha_lr_scale must be >= 0"):
        hp.replace(alpha_lr_scale=-1.0).validate()


@pytest.fixture(scope="module")
def baseline(setup):
    """``baseline(algo)``: ``(models, state, metrics)`` of a one-iteration run of a baseline, trained
    once per algorithm for this module's tests (so BC's program is compiled once, not per test)."""
    _, hp, _, data, physics = setup
    runs = {}

    def get(algo):
        if algo not in runs:
            cfg2, _ = config_lib.resolve("pendulum", algo, "smoke", dict(TINY, n_mpc=1))
            m2 = make_models(cfg2)
            runs[algo] = (m2, *jax.jit(lambda k: train(k, m2, hp, physics, data))(jax.random.PRNGKey(0)))
        return runs[algo]

    return get


SLOW = pytest.mark.skipif(not __import__("os").environ.get("GANMPC_SLOW_TESTS"),
                          reason="another full compile (~1-2 min); set GANMPC_SLOW_TESTS=1")


@pytest.mark.parametrize("algo", [pytest.param("l2-mpc-sa", marks=SLOW), pytest.param("l2-mpc-s", marks=SLOW), "bc"])
def test_baselines_train(baseline, algo):
    _, _, metrics = baseline(algo)
    if algo == "bc":
        assert metrics == {}
    else:
        assert np.all(np.isfinite(metrics["gen_loss"])) and np.all(np.isfinite(metrics["dyn_loss"]))


def test_partial_state_mask_is_the_papers_cheetah_table():
    """Table A.5: every position and rootx's velocity exposed, the other velocities masked."""
    cfg, _ = config_lib.resolve("cheetah", "gan-mpc", "smoke", {"state_mask": "partial"})
    models = make_models(cfg)
    layout = models.env.observation_layout
    mask = np.asarray(models.mask)
    pos, vel = layout["position"], layout["velocity"]
    assert mask.shape == (17,)
    assert np.all(mask[pos[0]:pos[1]] == 1) and mask[vel[0]] == 1 and np.all(mask[vel[0] + 1:vel[1]] == 0)
    with pytest.raises(ValueError, match="state_mask"):
        config_lib.resolve("pendulum", "gan-mpc", "smoke", {"state_mask": "partial"})


def test_fresh_generator_windows_change_the_generator_step_only(setup, run):
    """``gen_windows="fresh"``: each generator step trains on its own batch of demonstrator windows,
    so the cost ends elsewhere than with the iteration's one batch, while the rollouts, the dynamics
    and the discriminator (which keep the iteration's batch) come out the same; the L2 baselines'
    step traces with it too."""
    cfg, hp, models, data, physics = setup
    fns, (state, _) = run
    assert cfg.gen_windows == "fixed" and cfg.gen_steps >= 2
    fresh_cfg, _ = config_lib.resolve("pendulum", "gan-mpc", "smoke", dict(TINY, lr=1e-3, gen_windows="fresh"))
    fixed, _ = fns.step(state, hp, physics, data)
    fresh, _ = compiled(make_models(fresh_cfg)).step(state, hp, physics, data)

    def gap(a, b):
        return max(float(np.max(np.abs(np.asarray(x) - np.asarray(y)))) for x, y in
                   zip(jax.tree.leaves(a), jax.tree.leaves(b)))

    assert gap(fixed.buffer_obs, fresh.buffer_obs) == 0
    assert gap(fixed.dyn, fresh.dyn) < 1e-6 and gap(fixed.disc, fresh.disc) < 1e-6
    assert gap(fixed.cost, fresh.cost) > 1e-5
    l2_cfg, _ = config_lib.resolve("pendulum", "l2-mpc-sa", "smoke", dict(TINY, gen_windows="fresh"))
    l2 = compiled(make_models(l2_cfg))
    l2_state = jax.eval_shape(l2.init, jax.random.PRNGKey(0), hp, data)
    l2_next, _ = jax.eval_shape(l2.step, l2_state, hp, physics, data)
    assert jax.tree.structure(l2_next.cost) == jax.tree.structure(l2_state.cost)
    with pytest.raises(ValueError, match="gen_windows must be one of"):
        config_lib.resolve("pendulum", "gan-mpc", "smoke", {"gen_windows": "all"})


def test_a_dynamics_ensemble_traces_through_init_and_step(setup):
    """``dyn_ensemble=3``: the training state's dynamics carry a member axis through pre-training
    and an iteration (traced only: the ensemble's numbers are tests/test_models.py's)."""
    _, hp, _, data, physics = setup
    cfg, _ = config_lib.resolve("pendulum", "l2-mpc-s", "smoke", dict(TINY, dyn_ensemble=3))
    fns = compiled(make_models(cfg))
    state = jax.eval_shape(fns.init, jax.random.PRNGKey(0), hp, data)
    after, metrics = jax.eval_shape(fns.step, state, hp, physics, data)
    assert after.dyn.net["params"]["out"]["kernel"].shape == (3, 16, 3)
    assert metrics["dyn_heldout_h"].shape == ()
    with pytest.raises(ValueError, match="dyn_ensemble must be a positive integer"):
        config_lib.resolve("pendulum", "gan-mpc", "smoke", {"dyn_ensemble": 0})


def test_replay_starts_come_from_the_filled_rollouts_only():
    """``gen_start="replay"``: every start is a state of one of the first ``count`` rollouts."""
    from ganmpc_jax.train import _replay_states
    R, T, n, count = 5, 7, 3, 2
    filled = jnp.arange(count * T * n, dtype=jnp.float32).reshape(count, T, n) + 1.0
    buffer = jnp.full((R, T, n), jnp.nan).at[:count].set(filled)
    starts = np.asarray(jax.jit(_replay_states, static_argnums=3)(jax.random.PRNGKey(0), buffer, jnp.int32(count), 64))
    assert starts.shape == (64, n) and np.all(np.isfinite(starts))
    rows = {tuple(r) for r in np.asarray(filled).reshape(-1, n)}
    assert all(tuple(s) in rows for s in starts)
    assert len({tuple(s) for s in starts}) > 8  # spread over the rollouts' times, not one state


def test_replay_starts_are_refused_for_the_l2_baselines():
    for algo in ("l2-mpc-s", "l2-mpc-sa"):
        with pytest.raises(ValueError, match="gen_start"):
            config_lib.resolve("pendulum", algo, "smoke", {"gen_start": "replay"})
    cfg, _ = config_lib.resolve("pendulum", "gan-mpc", "smoke", {"gen_start": "replay"})
    assert cfg.gen_start == "replay"
    with pytest.raises(ValueError, match="gen_start must be one of"):
        config_lib.resolve("pendulum", "gan-mpc", "smoke", {"gen_start": "expert"})


@pytest.mark.parametrize("key, bad", [("terminal_value", -1.0), ("terminal_value", float("nan")),
                                      ("value_discount", 1.0), ("value_bandwidth", 0.0)])
def test_terminal_value_settings_are_checked(key, bad):
    with pytest.raises(ValueError, match=key):
        config_lib.resolve("pendulum", "gan-mpc", "smoke", {key: bad})


def test_relative_discriminator_input_is_gan_mpc_only():
    cfg, _ = config_lib.resolve("pendulum", "gan-mpc", "smoke", {"disc_input": "relative"})
    assert cfg.disc_input == "relative"
    for algo in ("bc", "l2-mpc-s", "l2-mpc-sa"):
        with pytest.raises(ValueError, match="disc_input"):
            config_lib.resolve("pendulum", algo, "smoke", {"disc_input": "relative"})


def test_non_saturating_generator_objective_is_gan_mpc_only():
    cfg, _ = config_lib.resolve("cheetah", "gan-mpc", "smoke", {"gen_objective": "non_saturating"})
    assert cfg.gen_objective == "non_saturating"
    for algo in ("bc", "l2-mpc-s", "l2-mpc-sa"):
        with pytest.raises(ValueError, match="gen_objective"):
            config_lib.resolve("cheetah", algo, "smoke", {"gen_objective": "non_saturating"})
    with pytest.raises(ValueError, match="gen_objective must be one of"):
        config_lib.resolve("cheetah", "gan-mpc", "smoke", {"gen_objective": "wgan"})


@SLOW
def test_the_non_saturating_objective_reaches_the_generator_step(setup):
    """``gen_objective`` picks the loss the generator's steps take: ``-E log Q`` is positive where the
    paper's ``E log(1 - Q)`` is negative, for the same discriminator."""
    cfg, hp, models, data, physics = setup
    cfg2, _ = config_lib.resolve("pendulum", "gan-mpc", "smoke", dict(TINY, gen_objective="non_saturating"))
    _, metrics = jax.jit(lambda k: train(k, make_models(cfg2), hp, physics, data))(jax.random.PRNGKey(0))
    assert np.all(np.asarray(metrics["gen_loss"]) > 0)
    assert np.all(np.isfinite(metrics["disc_loss"]))


@SLOW
def test_replay_starts_with_relative_windows_train(setup):
    cfg, hp, models, data, physics = setup
    cfg2, _ = config_lib.resolve("pendulum", "gan-mpc", "smoke",
                                 dict(TINY, gen_start="replay", disc_input="relative"))
    state, metrics = jax.jit(lambda k: train(k, make_models(cfg2), hp, physics, data))(jax.random.PRNGKey(0))
    for name in ("disc_loss", "gen_loss", "dyn_loss"):
        assert np.all(np.isfinite(metrics[name])), name
    assert int(state.buffer_count) == cfg2.n_mpc * cfg2.k_rollouts


def test_listening_delivers_events_in_its_block_only_and_none_listens_to_nothing():
    from ganmpc_jax import train as train_lib

    got = []
    with train_lib.listening(lambda *a: got.append(a)):
        train_lib._emit("evaluation", 1, 10, None)
    train_lib._emit("evaluation", 2, 10, None)  # outside: nobody hears it
    with train_lib.listening(None):
        train_lib._emit("evaluation", 3, 10, None)
    assert got == [("evaluation", 1, 10, None)] and train_lib._LISTENERS == []


def test_evaluation_events_carry_the_return_so_far_and_change_no_return(setup, baseline):
    """Each evaluation piece reports the episodes' mean return so far (which also ties the host
    callback to the piece's result: an event of the step count alone came one piece early), and
    the returns in pieces are the one-call returns. BC's policy: the cheapest program to compile."""
    from ganmpc_jax import train as train_lib

    _, hp, _, _, physics = setup
    m2, state, _ = baseline("bc")
    policy = train_lib.policy_of(state, hp)
    run = lambda progress: jax.jit(lambda k: train_lib.evaluate(  # noqa: E731
        k, m2, policy, physics, episodes=2, length=10, progress=progress))(jax.random.PRNGKey(3))
    got = []
    with train_lib.listening(lambda *a: got.append(a)):
        pieces = np.asarray(jax.block_until_ready(run(True)))
    whole = np.asarray(run(False))
    np.testing.assert_allclose(pieces, whole, rtol=1e-5, atol=1e-5)
    assert [int(e[1]) for e in got] == list(range(1, 11)) and all(e[0] == "evaluation" for e in got)
    so_far = [float(e[4]) for e in got]
    assert np.all(np.diff(so_far) >= 0)  # pendulum's reward is never negative
    assert so_far[-1] == pytest.approx(float(whole.mean()), rel=1e-5, abs=1e-5)
