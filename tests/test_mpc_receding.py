"""Receding-horizon control, learning through the solver, and the true MJX pendulum."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

from ganmpc_jax import mpc

T, DT = 8, 0.1


def _double_integrator(x, u, t, p):
    return jnp.array([x[0] + DT * x[1], x[1] + DT * p * u[0]])


def _quadratic_cost(x, u, t, q):
    stage = q[0] * x[0] ** 2 + q[1] * x[1] ** 2 + jnp.sum(u**2)
    return jnp.where(t == T, 10.0 * stage, stage)


def test_shift_warm_start():
    us = jnp.arange(6.0).reshape(3, 2)
    np.testing.assert_array_equal(mpc.shift(us), [[2, 3], [4, 5], [4, 5]])
    np.testing.assert_array_equal(mpc.shift(us, 0.0), [[2, 3], [4, 5], [0, 0]])
    with pytest.raises(ValueError, match="fill"):
        mpc.shift(us, "first")


def test_receding_horizon_scan_vmapped_over_envs_equals_a_python_loop():
    q, gain = jnp.array([1.0, 0.1]), jnp.asarray(1.0)
    solve = lambda x, us: mpc.ilqr(
        _quadratic_cost, _double_integrator, x, us, q, gain, num_iterations=5, u_min=-0.5, u_max=0.5
    )
    # The "real" system differs from the model (a weaker actuator), as for the imitators.
    def real_step(state, action):
        x_next = _double_integrator(state, action, 0, jnp.asarray(0.8))
        return x_next, x_next

    x0s = jnp.array([[1.0, 0.0], [-0.5, 0.3], [2.0, -1.0]])
    us0 = jnp.zeros((T, 1))
    episode = jax.jit(jax.vmap(lambda x0: mpc.receding_horizon(solve, real_step, x0, x0, us0, num_steps=12)))
    (final, _, _), steps = episode(x0s)

    step = jax.jit(lambda x, us: mpc.mpc_step(solve, x, us))
    for i in range(x0s.shape[0]):
        x, us = x0s[i], us0
        for k in range(12):
            out = step(x, us)
            np.testing.assert_allclose(steps.action[i, k], out.action, rtol=1e-5, atol=1e-6)
            x, us = real_step(x, out.action)[1], out.us_next
        np.testing.assert_allclose(final[i], x, rtol=1e-5, atol=1e-6)
    assert np.all(np.abs(np.asarray(steps.action)) <= 0.5)
    assert np.all(np.linalg.norm(np.asarray(final), axis=1) < np.linalg.norm(np.asarray(x0s), axis=1))  # it regulates


def test_a_given_guess_replaces_the_shifted_plan():
    q, gain = jnp.array([1.0, 0.1]), jnp.asarray(1.0)
    seen = []

    def solve(x, us):
        seen.append(us.shape)
        return mpc.ilqr(_quadratic_cost, _double_integrator, x, us, q, gain, num_iterations=3)

    guess = lambda x, us_shifted: jnp.full_like(us_shifted, -0.1) * x[0]  # e.g. a BC policy
    step = lambda s, a: (_double_integrator(s, a, 0, gain),) * 2
    (_, x_final, _), steps = jax.jit(
        lambda x0: mpc.receding_horizon(solve, step, x0, x0, jnp.zeros((T, 1)), num_steps=3, guess=guess)
    )(jnp.array([1.0, 0.0]))
    assert seen == [(T, 1)]
    assert steps.action.shape == (3, 1) and np.all(np.isfinite(np.asarray(x_final)))


@pytest.mark.slow
def test_inverse_problem_recovers_cost_weights():
    """Learn the state weights back from optimal trajectories, by gradient descent through iLQR."""
    with jax.enable_x64(True):
        gain = jnp.asarray(1.0)
        q_true = jnp.array([4.0, 0.5])
        x0s = jnp.array([[1.0, 0.0], [-1.0, 0.5], [0.5, -1.0], [0.0, 1.0]])
        us0 = jnp.zeros((T, 1))

        def plans(q):
            solve = lambda x0: mpc.ilqr(_quadratic_cost, _double_integrator, x0, us0, q, gain, num_iterations=6)
            return jax.vmap(solve)(x0s).xs

        demos = plans(q_true)

        def loss(log_q):
            return jnp.mean((plans(jnp.exp(log_q)) - demos) ** 2)

        opt = optax.adam(0.05)

        @jax.jit
        def descend(log_q):
            def step(carry, _):
                log_q, opt_state = carry
                value, grad = jax.value_and_grad(loss)(log_q)
                updates, opt_state = opt.update(grad, opt_state)
                return (optax.apply_updates(log_q, updates), opt_state), value

            (log_q, _), losses = jax.lax.scan(step, (log_q, opt.init(log_q)), None, length=200)
            return log_q, losses

        log_q, losses = descend(jnp.log(jnp.array([1.0, 1.0])))
        assert float(losses[-1]) < 1e-3 * float(losses[0])
        np.testing.assert_allclose(jnp.exp(log_q), q_true, rtol=0.05)


@pytest.mark.slow  # another full compile; CI's 15 minutes keep it out of the fast step
def test_closed_over_parameters_are_differentiated():
    """A cost that closes over its (MLP) parameters gets the same gradient as one that takes them."""
    with jax.enable_x64(True):
        key = jax.random.PRNGKey(0)
        w1 = 0.5 * jax.random.normal(key, (2, 16))
        w2 = 0.5 * jax.random.normal(jax.random.split(key)[0], (16, 2))

        def net_cost(x, u, t, params):
            a, b = params
            terminal = jnp.sum((jnp.tanh(x @ a) @ b) ** 2) + jnp.sum(x**2)
            return jnp.where(t == T, terminal, jnp.sum(x**2) + jnp.sum(u**2))

        x0, us0, gain = jnp.array([1.0, -0.5]), jnp.zeros((T, 1)), jnp.asarray(1.0)

        def explicit(params):
            return mpc.ilqr(net_cost, _double_integrator, x0, us0, params, gain, num_iterations=8).cost

        def closed(params):
            cost = lambda x, u, t, _: net_cost(x, u, t, params)
            return mpc.ilqr(cost, _double_integrator, x0, us0, None, gain, num_iterations=8).cost

        g_explicit = jax.grad(explicit)((w1, w2))
        g_closed = jax.grad(closed)((w1, w2))
        for a, b in zip(jax.tree.leaves(g_explicit), jax.tree.leaves(g_closed)):
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)
        assert float(jnp.abs(g_explicit[0]).max()) > 0


# ------------------------------------------------------------------------------------------------
# The true MJX pendulum (dm_control pendulum-swingup): the torque is too weak to lift the pole
# directly, so the MPC has to pump energy over several swings.


def _pendulum_env():
    try:
        from ganmpc_jax import envs
    except ImportError:
        return None
    make = getattr(envs, "make", None)
    if make is None:
        return None
    try:
        return make("pendulum")
    except (NotImplementedError, FileNotFoundError) as err:  # the envs are still being written
        pytest.skip(f"envs.make('pendulum') is not available yet: {err}")


@pytest.mark.slow
def test_pendulum_swing_up_with_true_mjx_dynamics():
    env = _pendulum_env()
    if env is None:
        pytest.skip("ganmpc_jax.envs.make is not available yet")
    horizon = 20

    def dynamics(x, u, t, p):
        # The planner's model is the env itself: x = (hinge angle, angular velocity).
        d = env.step(env.reset_to(x[:1], x[1:]), u).pipeline_state
        return jnp.concatenate([d.qpos, d.qvel])

    # Gravity's angular acceleration at the horizontal, k = m g l / I, read off one step.
    k = float(dynamics(jnp.array([jnp.pi / 2, 0.0]), jnp.zeros(1), 0, None)[1] / env.dt)
    assert k > 0

    def cost(x, u, t, p):
        # Energy shaping (upright at rest has e = k) plus the height; angle 0 is upright.
        e = 0.5 * x[1] ** 2 + k * jnp.cos(x[0])
        c = ((e - k) / k) ** 2 + (1 - jnp.cos(x[0])) + 0.01 * (x[1] * jnp.cos(x[0] / 2)) ** 2 + 0.01 * jnp.sum(u**2)
        return jnp.where(t == horizon, 5.0 * c, c)

    solve = lambda x, us: mpc.ilqr(cost, dynamics, x, us, None, None, num_iterations=5, u_min=-1.0, u_max=1.0)

    def env_step(state, action):
        state = env.step(state, action)
        d = state.pipeline_state
        return state, jnp.concatenate([d.qpos, d.qvel])

    down = jnp.array([jnp.pi, 0.0])
    run = jax.jit(
        lambda: mpc.receding_horizon(
            solve, env_step, env.reset_to(down[:1], down[1:]), down, 0.5 * jnp.ones((horizon, 1)), num_steps=450
        )
    )
    (final_state, _, _), steps = run()
    upright = np.cos(np.asarray(steps.x[:, 0]))
    assert np.all(np.abs(np.asarray(steps.action)) <= 1.0)
    assert upright[0] < -0.99  # it started hanging down
    # At the top within the env's reward band (8 degrees) for the last 40 steps (0.8 s).
    assert np.all(upright[-40:] > np.cos(np.radians(8.0))), upright[-60:]
    assert float(final_state.reward) == pytest.approx(1.0)
