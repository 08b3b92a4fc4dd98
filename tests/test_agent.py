"""The receding-horizon agent: warm-started solves against cold ones, the flow stage cost, the targets."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ganmpc_jax import config as config_lib, demos, mpc
from ganmpc_jax.agent import (make_generator, make_models, make_planner, make_receding_actor, nearest_demo_path,
                              with_terminal_value)
from ganmpc_jax.models.cost import CostConfig, bind_cost_params, make_cost
from ganmpc_jax.normalize import NormStats
from ganmpc_jax.train import demo_data, init_state, policy_of

# Tiny models, a solve budget large enough to converge, and a tolerance so that converged solves stop.
TINY = dict(num_demos=4, traj_len=20, n_pre=1, horizon=4, gen_len=4, batch_size=4, dyn_hidden=(16, 16),
            cost_hidden=(16, 16), policy_hidden=(16,), next_state_hidden=(16,), disc_hidden=8,
            ilqr_iterations=40, bc_epochs=1, ns_epochs=1, gen_rollout="receding", cost_init_scale=1.0)


@pytest.fixture(scope="module")
def trained(pendulum_demo_file):
    cfg, hp = config_lib.resolve("pendulum", "gan-mpc", "smoke", dict(TINY, lr=1e-3))
    data = demo_data(demos.load("pendulum", pendulum_demo_file), cfg)
    state = jax.jit(lambda k: init_state(k, make_models(cfg), hp, data))(jax.random.PRNGKey(0))
    return cfg, hp, data, policy_of(state, hp)


def _models(cfg, **changes):
    return make_models(dataclasses.replace(cfg, **changes))


def test_warm_started_decisions_reach_the_cold_solutions(trained):
    cfg, _, data, policy = trained
    obs = data.obs[0, :6]
    runs = {}
    for guess in ("bc", "warm"):
        init, act = make_receding_actor(_models(cfg, mpc_guess=guess, ilqr_cost_tol=1e-6))

        @jax.jit
        def decide(carry, x, act=act):
            return act(policy, carry, x)

        carry, actions = init(), []
        for x in obs:  # consecutive states of a demonstration: neighbouring problems
            carry, a = decide(carry, x)
            actions.append(a)
        runs[guess] = (np.stack(actions), carry)
    (a_cold, c_cold), (a_warm, c_warm) = runs["bc"], runs["warm"]
    assert int(c_cold.steps) == int(c_warm.steps) == len(obs)
    assert int(c_warm.iterations) >= len(obs) and bool(c_warm.started)
    np.testing.assert_allclose(a_warm[0], a_cold[0], atol=1e-6)  # the first decision has no plan yet
    np.testing.assert_allclose(a_warm, a_cold, atol=2e-2)  # the same local solutions
    # The carry is the last plan shifted one stage (its last control repeated): the next warm start.
    np.testing.assert_allclose(c_warm.us[-1], c_warm.us[-2], atol=1e-7)


@pytest.mark.slow  # another full compile; CI's 15 minutes keep it out of the fast step
def test_generator_gradients_agree_with_and_without_warm_start(trained):
    """The implicit gradient does not depend on the guess: at converged solutions they agree."""
    cfg, _, data, policy = trained
    grads = {}
    for guess in ("bc", "warm"):
        gen = make_generator(_models(cfg, mpc_guess=guess, ilqr_cost_tol=1e-7))

        def loss(cost, gen=gen):
            xs, _ = gen(policy._replace(cost=cost), data.obs[1, 0])
            return jnp.sum(xs**2)

        grads[guess] = jax.jit(jax.grad(loss))(policy.cost)
    flat_c, flat_w = (np.concatenate([np.ravel(x) for x in jax.tree.leaves(grads[g])]) for g in ("bc", "warm"))
    assert np.all(np.isfinite(flat_c)) and np.linalg.norm(flat_c) > 0
    np.testing.assert_allclose(flat_w, flat_c, rtol=0.05, atol=0.05 * np.abs(flat_c).max())


def test_flow_stage_cost_is_the_transition_residual(trained):
    cfg, _, data, policy = trained
    x = data.obs[0, 3]
    # A stand-in residual (u - p, 0, 0): zero where the action makes the transition the demonstrator's.
    def flow_fn(xx, uu, p):
        return jnp.concatenate([uu - p, jnp.zeros(2)]), xx

    cost = make_cost(CostConfig(3, 1, cfg.horizon, (8,), stage="flow"), flow_fn=flow_fn)
    params = bind_cost_params(cost.init(jax.random.PRNGKey(1)), x, policy.obs_stats, action_weight=0.0,
                              flow=jnp.array([0.3]))
    terms = jax.jit(cost.terms)
    assert float(terms(x, jnp.array([0.3]), jnp.int32(0), params).distance) == pytest.approx(0.0, abs=1e-12)
    assert float(terms(x, jnp.array([0.5]), jnp.int32(0), params).distance) == pytest.approx(0.04, rel=1e-4)
    assert float(terms(x, jnp.array([0.0]), jnp.int32(cfg.horizon), params).distance) == 0.0  # no terminal term
    with pytest.raises(ValueError, match="flow_fn"):
        make_cost(CostConfig(3, 1, cfg.horizon, (8,), stage="flow"))


def test_flow_planner_solves_with_the_learned_models(trained):
    cfg, _, data, policy = trained
    res = jax.jit(make_planner(_models(cfg, stage_cost="flow")))(policy, data.obs[0, 3])
    assert np.all(np.isfinite(np.asarray(res.us))) and np.all(np.abs(np.asarray(res.us)) <= 1.0)
    assert float(res.cost) <= float(res.cost_init) + 1e-6


def test_the_nearest_demo_path_follows_the_demonstration_from_the_nearest_state():
    rng = np.random.default_rng(0)
    paths = jnp.asarray(rng.normal(size=(3, 9, 2)), jnp.float32)
    stats = NormStats(jnp.zeros(2), jnp.array([1.0, 10.0]))
    H, ones = 3, jnp.ones(2)
    for r, t in ((0, 0), (2, 5), (1, 3)):  # (2, 5): the last state that has H successors
        got = nearest_demo_path(paths, stats, paths[r, t] + 1e-3, H, ones)
        np.testing.assert_array_equal(got, paths[r, t + 1: t + 1 + H])
    # The distance is in std units over the observed entries: a masked entry does not count.
    obs = jnp.array([paths[1, 2, 0], 1e3])
    np.testing.assert_array_equal(nearest_demo_path(paths, stats, obs, H, jnp.array([1.0, 0.0])), paths[1, 3:6])
    # A state without H successors is never the start: from (2, 8) the path is a candidate's (t <= 5).
    got = nearest_demo_path(paths, stats, paths[2, 8], H, ones)
    assert any(np.array_equal(got, paths[r, t + 1: t + 1 + H]) for r in range(3) for t in range(9 - H))
    with pytest.raises(ValueError, match="longer than the horizon"):
        nearest_demo_path(paths, stats, paths[0, 0], 9, ones)


def test_nearest_demo_targets_are_built_and_planned_with(trained):
    """``track_target="nearest_demo"``: init keeps the demonstrations' states in the state and the
    planner tracks their path; it needs the track cost."""
    cfg, hp, data, policy = trained
    nd = dataclasses.replace(cfg, stage_cost="track", action_ref="guess", track_target="nearest_demo")  # pendulum: flow
    shapes = jax.eval_shape(lambda k: init_state(k, make_models(nd), hp, data), jax.random.PRNGKey(0))
    assert shapes.demo_paths.shape == data.obs.shape
    assert jax.eval_shape(lambda k: init_state(k, make_models(cfg), hp, data), jax.random.PRNGKey(0)).demo_paths is None
    res = jax.jit(make_planner(make_models(nd)))(policy._replace(demo_paths=data.obs), data.obs[0, 3] + 0.01)
    assert np.all(np.isfinite(np.asarray(res.us))) and float(res.cost) <= float(res.cost_init) + 1e-6
    with pytest.raises(ValueError, match="track_target='nearest_demo'.*stage_cost='flow'"):
        dataclasses.replace(cfg, stage_cost="flow", track_target="nearest_demo")


@pytest.mark.slow  # another full compile; CI's 15 minutes keep it out of the fast step
def test_episodes_one_at_a_time_equal_the_vmapped_batch(trained):
    """``episode_batching="map"`` (each solve exits on its own) gives the vmapped evaluation's episodes."""
    cfg, _, _, policy = trained
    from ganmpc_jax import envs
    from ganmpc_jax.agent import make_episode_chunks

    physics = envs.physics_params("pendulum", pole_mass=2.0)
    out = {}
    for batching in ("vmap", "map"):
        start, advance = make_episode_chunks(_models(cfg, episode_batching=batching, mpc_guess="warm",
                                                     ilqr_iterations=3, ilqr_cost_tol=1e-4))
        run = jax.jit(lambda k, start=start, advance=advance: advance(policy, start(k, physics, 2), physics, 4))
        states, (obs, actions, rewards) = run(jax.random.PRNGKey(3))
        out[batching] = (np.asarray(obs), np.asarray(actions), np.asarray(states.mpc.iterations))
    for a, b in zip(out["vmap"][:2], out["map"][:2]):
        np.testing.assert_allclose(a, b, atol=1e-5)
    # Batched and single arithmetic round differently, so a solve may stop one iteration apart.
    assert np.all(np.abs(out["vmap"][2] - out["map"][2]) <= 1)


def test_settings_layer_paper_then_ours_then_preset():
    """configs/<task>.json: the paper's settings, then our measured per-task choices, then the preset."""
    from ganmpc_jax.settings import HPARAM_KEYS, STATIC_KEYS, TASKS, our_settings, paper_settings

    for task in TASKS:
        assert set(our_settings(task)) <= set(STATIC_KEYS + HPARAM_KEYS)
        assert set(paper_settings(task)) <= set(STATIC_KEYS + HPARAM_KEYS)
    cfg, hp = config_lib.resolve("pendulum", "gan-mpc", "paper")
    assert (cfg.stage_cost, cfg.action_ref, hp.action_weight) == ("flow", "zero", pytest.approx(0.01))
    cfg, hp = config_lib.resolve("cartpole", "gan-mpc", "paper")  # ours for cartpole: Algorithm 1 literally
    assert (cfg.stage_cost, cfg.action_ref, cfg.disc_steps, hp.lr) == ("track", "zero", 1, pytest.approx(1e-5))
    assert cfg.n_dyn == 20  # cartpole's own dynamics epochs (session 17); the paper's 2 below
    cfg, hp = config_lib.resolve("cheetah", "gan-mpc", "paper")  # ours: the MPC held to its BC plan (session 26)
    assert (cfg.stage_cost, cfg.action_ref, hp.action_weight, cfg.n_dyn) == ("track", "guess", pytest.approx(300.0), 5)
    # ... at the demonstrator's body and torso x1.25 only; every other body keeps the library's 0.3
    # (sessions 27, 29).
    for physics, weight in (({"torso_mass": 1.0}, 300.0), ({"torso_mass": 1.25}, 300.0), ({"torso_mass": 2.0}, 0.3),
                            ({"broken_ankle": "front"}, 0.3), ({"torso_mass": 1.25, "broken_ankle": "back"}, 0.3)):
        c2, h2 = config_lib.resolve("cheetah", "l2-mpc-s", "paper", physics=physics)
        assert h2.action_weight == pytest.approx(weight) and c2 == dataclasses.replace(cfg, algo="l2-mpc-s"), physics
    assert config_lib.resolve("cheetah", "gan-mpc", "paper", {"action_weight": 5.0},
                              physics={"torso_mass": 1.0})[1].action_weight == pytest.approx(5.0)  # overrides last
    with pytest.raises(ValueError, match="torso_mass"):
        config_lib.resolve("cheetah", "gan-mpc", "paper", physics={"torso_mass": 0.0})
    lit, _ = config_lib.resolve("pendulum", "gan-mpc", "paper-literal")
    assert (lit.stage_cost, lit.mpc_guess, lit.ilqr_cost_tol, lit.ilqr_line_search) == ("track", "bc", None, "parallel")
    # paper-literal starts from the paper's settings alone: no task choice of ours survives it
    assert (lit.terminal_value, lit.n_dyn) == (0.0, 2)
    lit, lit_hp = config_lib.resolve("cartpole", "gan-mpc", "paper-literal")
    assert (lit.n_dyn, lit.disc_steps, lit.cost_init_scale, lit_hp.lr) == (2, 1, 1.0, pytest.approx(1e-5))
    over, _ = config_lib.resolve("pendulum", "gan-mpc", "paper", {"stage_cost": "track"})
    assert over.stage_cost == "track"


def test_per_body_settings_are_hyperparameters_only_and_reach_sweeps_and_cells(monkeypatch):
    """``ours.by_physics``: a sweep over bodies gets each body's value in one compile (traced only),
    a table cell its row's; an entry setting a static key is refused, naming the file."""
    from ganmpc_jax import reproduce, settings, sweep

    points = sweep.grid({"torso_mass": [1.0, 2.0]}, {}, seeds=1)
    assert [h.action_weight for h in sweep.point_hparams("cheetah", "gan-mpc", points)] == pytest.approx([300.0, 0.3])
    assert [h.action_weight for h in sweep.point_hparams("cheetah", "gan-mpc", points, preset="paper-literal")] == (
        pytest.approx([0.01, 0.01]))  # paper-literal: none of ours
    labels = {c.label: reproduce._resolve(c, "paper", {})[1].action_weight for c in reproduce.cells("cheetah", ["gan-mpc"])}
    assert labels.pop("M1 F1 B1") == pytest.approx(300.0) and labels.pop("M1.25 F1 B1") == pytest.approx(300.0)
    assert len(labels) == 10
    assert all(w == pytest.approx(0.3) for w in labels.values()), labels
    real = settings._task_file

    def with_static(task):
        out = real(task)
        out["ours"]["by_physics"][0]["settings"]["n_dyn"] = 7
        return out

    monkeypatch.setattr(settings, "_task_file", with_static)
    with pytest.raises(ValueError, match=r"configs/cheetah.json: ours.by_physics may set hyperparameters only.*n_dyn"):
        config_lib.resolve("cheetah", "gan-mpc", "paper")


def test_the_terminal_value_enters_the_terminal_cost_only_whether_t_is_constant_or_traced():
    """``w (1 - V(x_T))`` is added at ``t == T`` alone, with the solver's constant stage times and
    with traced ones (``vmap`` over ``t``): both trajectory costs are the stage costs plus it."""
    T, w = 3, 5.0
    base = lambda x, u, t, p: p * jnp.sum(x**2) + jnp.sum(u**2) + t
    value = lambda vp, x: jnp.tanh(vp @ x)
    cost = with_terminal_value(base, value, w, T)
    xs = jnp.arange(12.0).reshape(T + 1, 3) / 10.0
    us = jnp.ones((T, 1))
    params = (2.0, jnp.array([0.3, -0.2, 0.1]))
    expected = sum(float(base(xs[t], us[t], t, 2.0)) for t in range(T))
    expected += float(base(xs[T], jnp.zeros(1), T, 2.0)) + w * (1.0 - float(value(params[1], xs[T])))
    for concrete in (True, False):
        got = jax.jit(lambda xs, us, c=concrete: mpc.trajectory_cost(cost, xs, us, params, concrete_time=c))(xs, us)
        np.testing.assert_allclose(float(got), expected, rtol=1e-6)
    assert float(cost(xs[1], us[1], 1, params)) == pytest.approx(float(base(xs[1], us[1], 1, 2.0)))


def test_the_terminal_value_is_built_for_the_mpc_algorithms_only():
    """BC plans nothing, so ``terminal_value > 0`` fits no value for it (a task default for the MPC
    algorithms costs BC nothing)."""
    for algo, built in (("bc", False), ("gan-mpc", True), ("l2-mpc-s", True)):
        cfg, _ = config_lib.resolve("pendulum", algo, "smoke", dict(TINY, terminal_value=10.0))
        assert (make_models(cfg).value is not None) == built, algo
    # Pendulum's own default has it (configs/pendulum.json, "ours"); cartpole's does not.
    assert make_models(config_lib.resolve("pendulum", "gan-mpc", "smoke", TINY)[0]).value is not None
    assert make_models(config_lib.resolve("cartpole", "gan-mpc", "smoke", TINY)[0]).value is None


@pytest.mark.slow  # its own init and planner compiles (~100 s on one CPU core): outside CI's fast step
def test_terminal_value_is_fitted_at_init_and_pulls_the_plan_towards_it(pendulum_demo_file):
    """``terminal_value > 0``: init fits the occupancy value to its targets, and the MPC's plan ends
    where that value is higher than where its BC guess ends (the term is the plan's end cost)."""
    cfg, hp = config_lib.resolve("pendulum", "gan-mpc", "smoke",
                                 dict(TINY, ilqr_iterations=10, ns_epochs=5, terminal_value=50.0))
    models = make_models(cfg)
    data = demo_data(demos.load("pendulum", pendulum_demo_file), cfg)
    state = jax.jit(lambda k: init_state(k, models, hp, data))(jax.random.PRNGKey(0))
    policy = policy_of(state, hp)
    assert policy.value is not None
    value = jax.vmap(models.value.apply, in_axes=(None, 0))
    states = data.obs.reshape(-1, data.obs.shape[-1])
    targets = models.value.targets(jax.random.split(jax.random.fold_in(jax.random.PRNGKey(0), 7), 3)[2],
                                   data.obs, state.obs_stats).reshape(-1)
    assert np.corrcoef(np.asarray(value(policy.value, states)), np.asarray(targets))[0, 1] > 0.8

    plan = jax.jit(jax.vmap(lambda x: make_planner(models)(policy, x)))
    starts = data.obs[:, 0]
    result = plan(starts)

    def guess_end(x):
        def step(x, _):
            return models.dynamics.apply(policy.dyn, x, models.policy.apply(policy.bc, x)), None
        return jax.lax.scan(step, x, None, length=cfg.horizon)[0]

    v_plan = value(policy.value, result.xs[:, -1])
    v_guess = value(policy.value, jax.vmap(guess_end)(starts))
    assert np.all(np.asarray(v_plan) >= np.asarray(v_guess) - 1e-4) and float(jnp.sum(v_plan - v_guess)) > 0
