#!/usr/bin/env python
"""How far can the MPC get when nothing is learned? The pendulum planner with the true physics.

GAN-MPC's closed loop on pendulum stands on three learned parts: the imitator's dynamics model,
the demonstrator's transition (BC action through a demonstrator-dynamics model, for the ``flow``
stage cost) and the BC initial guess. This script swaps all three for exact ones and keeps the
rest of the planner as the tables run it (iLQR with box limits, ``flow`` stage cost, effort
penalty, receding horizon, the same evaluation protocol):

  * the imitator's dynamics: one step of the imitator's own physics (MuJoCo's Euler step written
    out with the variant's constants, checked against the MJX env at start-up);
  * the demonstrator's transition from a state: one step of the demonstrator's physics under
    the shipped demonstrator's own action (the brax SAC expert that recorded the demonstrations);
  * the initial guess: that expert's actions rolled through the imitator's true dynamics;
  * no learned terminal term (``gamma`` 0).

So a shortfall here is the planner's (its cost, horizon and iterations), not the models'. Variants:

  * ``expert``       the demonstrator's policy in the imitator's body (a perfect BC);
  * ``oracle``       the MPC above, with the config's horizon and iLQR budget (``--set`` changes
                     them, e.g. ``horizon=30,ilqr_iterations=20``);
  * ``oracle-value`` the same plus a terminal cost ``w (1 - V(x_H))`` from the demonstrator's
                     discounted reward-to-go ``V`` (a small MLP regressed on the demonstrations'
                     rewards, discount ``--value-discount``, scaled to [0, 1]; ``w`` from
                     ``--value-weight``, a list runs each). A diagnostic, not the method: the
                     method never reads a reward. It asks whether a terminal cost that knows what
                     lies past the horizon can lift the planner, i.e. what the terminal slot that
                     GAN-MPC trains could hold at best;
  * ``oracle-density`` the same with a reward-free ``V``: the "reward" is the demonstrator's own
                     state density (a Gaussian kernel, bandwidth ``--density-bandwidth`` in
                     normalised units, scaled to a maximum of 1), so ``V`` values states from
                     which the demonstrator soon spends its time where it spends most of it.

Rolled out on the evaluation key of training seed ``--seed`` (default 100, a tuning seed:
``PRNGKey(1_000_100)``, the initial states that ``ganmpc-jax sweep --first-seed 100`` evaluates on, so
that the learned imitators' sweep records compare episode by episode; the tables use seeds 0-2);
``--key`` sets another key. One JSON line per variant:

    python bin/oracle_mpc.py --physics pole_mass=3 --episodes 8
    python bin/oracle_mpc.py --physics pole_mass=3 --episodes 8 --variants oracle --set horizon=30

Pendulum only: its observation ``(cos q, sin q, qdot)`` maps back to MuJoCo's state exactly.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import flax.linen as nn
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import optax

from ganmpc_jax import config as cfg_lib, demos as demos_lib, envs, experts
from ganmpc_jax.cli import CliError, _parse_set as parse_set
from ganmpc_jax.agent import MPCParams, make_models
from ganmpc_jax.envs.base import edit_model, load_model
from ganmpc_jax.envs.pendulum import TASK as PENDULUM
from ganmpc_jax.evaluate import eval_seed
from ganmpc_jax.models.cost import CostConfig, make_cost
from ganmpc_jax.normalize import fit_stats, fit_transition_stats
from ganmpc_jax.train import compiled, demo_data


def pendulum_constants(**physics):
    """The pendulum variant's constants, read from its compiled MuJoCo model: ``(I, b, d, g, h)``
    with joint-space inertia ``I``, gravity torque ``b sin q``, damping ``d``, gear ``g``, timestep ``h``."""
    model = edit_model(PENDULUM, load_model(PENDULUM.xml), **physics)
    data = mujoco.MjData(model)
    data.qpos[:] = np.pi / 2
    mujoco.mj_forward(model, data)
    inertia = np.zeros((1, 1))
    mujoco.mj_fullM(model, data, inertia)  # mujoco 4: (m, d, dst)
    return (float(inertia[0, 0]), float(data.qfrc_bias[0]), float(model.dof_damping[0]),
            float(model.actuator_gear[0, 0]), float(model.opt.timestep))


def true_step(constants):
    """``f(obs (3,), action (1,)) -> next obs``: MuJoCo's Euler step of the pendulum (damping
    implicit, as mj_Euler integrates it) written out, since differentiating MJX's step twice in
    every iLQR stage compiles for tens of minutes on CPU. Checked against the MJX env by
    :func:`check_true_step`."""
    inertia, bias, damping, gear, h = constants

    def f(x, u):
        q = jnp.arctan2(x[1], x[0])
        qd = x[2]
        qacc = (gear * jnp.clip(u[0], -1.0, 1.0) - bias * jnp.sin(q) - damping * qd) / (inertia + h * damping)
        qd1 = qd + h * qacc
        q1 = q + h * qd1
        return jnp.stack([jnp.cos(q1), jnp.sin(q1), qd1])

    return f


def check_true_step(env, physics, f, key, num=256):
    """Largest gap between ``f`` and one MJX env step, over random states and actions."""
    kq, kv, ku = jax.random.split(key, 3)
    q = jax.random.uniform(kq, (num, 1), minval=-np.pi, maxval=np.pi)
    qd = jax.random.uniform(kv, (num, 1), minval=-8.0, maxval=8.0)
    u = jax.random.uniform(ku, (num, 1), minval=-1.0, maxval=1.0)

    def one(q, qd, u):
        s = env.reset_to(q, qd, physics=physics)
        return env.step(s, u, physics=physics).obs, f(s.obs, u)

    mjx_next, ours = jax.jit(jax.vmap(one))(q, qd, u)
    return float(jnp.max(jnp.abs(mjx_next - ours)))


def oracle_models(config, f_imitator, f_demo, expert_fn, delta_std):
    """``config``'s models with the dynamics, the flow target and the guess replaced by exact ones:
    ``f_imitator`` and ``f_demo`` are :func:`true_step` functions of the two bodies."""
    models = make_models(config)
    env = models.env

    def flow_fn(x, u, _params):
        want = f_demo(x, expert_fn(x))
        return (f_imitator(x, u) - want) / delta_std, want

    dynamics = models.dynamics._replace(apply=lambda _p, x, u: f_imitator(x, u),
                                        dynamics=lambda x, u, _t, _p: f_imitator(x, u))
    policy = models.policy._replace(apply=lambda _p, x: expert_fn(x))
    n, m = env.observation_size, env.action_size
    cost = make_cost(CostConfig(n, m, config.horizon, config.cost_hidden, config.activation,
                                out_init_scale=float(config.cost_init_scale), stage="flow"), flow_fn=flow_fn)
    return models._replace(dynamics=dynamics, policy=policy, cost=cost)


class _Value(nn.Module):
    @nn.compact
    def __call__(self, x):
        x = x * jnp.array([1.0, 1.0, 1.0 / 8.0])  # (cos, sin, qdot / qdot's scale)
        for _ in range(2):
            x = nn.tanh(nn.Dense(128)(x))
        return nn.Dense(1)(x)[0]


def demo_density(demos, bandwidth, key, refs=5000):
    """``(N, T)``: a Gaussian kernel density of the demonstrator's states at each recorded state
    (normalised coordinates, ``refs`` reference states drawn from the demonstrations), scaled so
    that its largest value is 1. Reward-free: it reads states only."""
    obs = np.asarray(demos.obs[:, :-1], np.float64)
    n, t, d = obs.shape
    flat = obs.reshape(-1, d)
    mean, std = flat.mean(0), flat.std(0) + 1e-6
    z = (flat - mean) / std
    ref = z[np.asarray(jax.random.choice(key, z.shape[0], (min(refs, z.shape[0]),), replace=False))]
    dens = np.concatenate([np.exp(-((c[:, None, :] - ref[None]) ** 2).sum(-1) / (2 * bandwidth**2)).mean(1)
                           for c in np.array_split(z, 50)])
    return (dens / dens.max()).reshape(n, t)


def fit_demo_value(demos, discount, key, rewards=None, steps=3000, batch=1024):
    """``V(obs) -> ()``: the demonstrator's discounted reward-to-go in units of ``1 / (1 - discount)``,
    regressed on the recorded demonstrations (states whose tail of the episode leaves
    ``discount ** k < 0.02`` unseen); ``rewards (N, T)`` replaces the recorded rewards.
    Returns ``(V, rmse on a held-out 10% of demonstrations)``."""
    rewards = np.asarray(demos.rewards if rewards is None else rewards, np.float64)
    n, t = rewards.shape
    togo = np.zeros_like(rewards)
    acc = np.zeros(n)
    for i in range(t - 1, -1, -1):
        acc = rewards[:, i] + discount * acc
        togo[:, i] = acc
    keep = t - int(np.ceil(np.log(0.02) / np.log(discount)))
    if keep < 1:
        raise SystemExit(f"--value-discount {discount}: its horizon is longer than the {t}-step demonstrations")
    obs = np.asarray(demos.obs[:, :keep], np.float32)
    target = (togo[:, :keep] * (1.0 - discount)).astype(np.float32)
    held = max(1, n // 10)
    x_tr, y_tr = jnp.asarray(obs[held:].reshape(-1, 3)), jnp.asarray(target[held:].reshape(-1))
    x_te, y_te = jnp.asarray(obs[:held].reshape(-1, 3)), jnp.asarray(target[:held].reshape(-1))
    net = _Value()
    params = net.init(key, jnp.zeros(3))
    opt = optax.adam(1e-3)
    state = opt.init(params)
    apply = jax.vmap(net.apply, in_axes=(None, 0))

    @jax.jit
    def step(params, state, k):
        i = jax.random.randint(k, (batch,), 0, x_tr.shape[0])
        loss, g = jax.value_and_grad(lambda p: jnp.mean((apply(p, x_tr[i]) - y_tr[i]) ** 2))(params)
        upd, state = opt.update(g, state)
        return optax.apply_updates(params, upd), state, loss

    for k in jax.random.split(key, steps):
        params, state, _ = step(params, state, k)
    rmse = float(jnp.sqrt(jnp.mean((apply(params, x_te) - y_te) ** 2)))
    return (lambda x: net.apply(params, x)), rmse


def with_terminal_value(models, value_fn, weight):
    """``models`` with ``weight * (1 - V(x_T))`` added to the MPC cost at the terminal call."""
    base, horizon = models.cost, models.config.horizon

    def cost(x, u, t, params):
        return base.cost(x, u, t, params) + jnp.where(t == horizon, weight * (1.0 - value_fn(x)), 0.0)

    return models._replace(cost=base._replace(cost=cost))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    p.add_argument("--physics", default="pole_mass=3", help="the imitator, e.g. pole_mass=3")
    p.add_argument("--seed", type=int, default=100, help="tuning seed (>= 100; the tables use 0..2)")
    p.add_argument("--key", type=int, help="evaluation PRNG key (default: the seed's, 1_000_000 + seed)")
    p.add_argument("--episodes", type=int, default=8)
    p.add_argument("--length", type=int, default=1000)
    p.add_argument("--set", default="", help="config overrides, e.g. horizon=30,ilqr_iterations=20")
    p.add_argument("--variants", default="expert,oracle")
    p.add_argument("--value-weight", default="10", help="oracle-value: terminal weights, e.g. 10,100")
    p.add_argument("--value-discount", type=float, default=0.99, help="oracle-value: V's discount")
    p.add_argument("--density-bandwidth", type=float, default=0.3, help="oracle-density: the kernel's width")
    p.add_argument("--out", help="append the JSON lines to this file too")
    args = p.parse_args()
    variants = args.variants.split(",")
    unknown = [v for v in variants if v not in ("expert", "oracle", "oracle-value", "oracle-density")]
    if unknown:
        raise SystemExit(f"--variants: unknown {unknown}; allowed: expert, oracle, oracle-value, oracle-density")
    try:
        value_weights = [float(w) for w in args.value_weight.split(",")]
    except ValueError:
        raise SystemExit(f"--value-weight: expected numbers separated by commas, got {args.value_weight!r}") from None
    if not all(np.isfinite(w) and w >= 0 for w in value_weights):
        raise SystemExit(f"--value-weight: each weight must be finite and >= 0, got {args.value_weight!r}")
    if not 0.0 < args.value_discount < 1.0:
        raise SystemExit(f"--value-discount: must be in (0, 1), got {args.value_discount}")

    task = "pendulum"
    physics = {k: float(v) for k, v in (item.split("=") for item in filter(None, args.physics.split(",")))}
    try:
        overrides = parse_set(args.set, hparams=True)  # the CLI's --set: its keys and value checks
    except CliError as e:
        raise SystemExit(str(e)) from None
    config, hparams = cfg_lib.resolve(task, "gan-mpc", "paper", {**overrides, "stage_cost": "flow"},
                                        physics=physics)
    demos = demos_lib.load(task)
    data = demo_data(demos, config)
    n = data.obs.shape[-1]
    obs_flat, next_flat = data.obs[:, :-1].reshape(-1, n), data.obs[:, 1:].reshape(-1, n)
    delta_std = fit_transition_stats(obs_flat, next_flat).delta.std  # the flow cost's unit, as in training
    expert_fn = experts.load(experts.shipped_path(task)).policy()
    physics_params = envs.physics_params(task, **physics)
    demo_ret = float(data.demo_return)
    key_seed = eval_seed(args.seed) if args.key is None else args.key
    key = jax.random.PRNGKey(key_seed)

    f_imitator, f_demo = true_step(pendulum_constants(**physics)), true_step(pendulum_constants())
    models = oracle_models(config, f_imitator, f_demo, expert_fn, delta_std)
    for name, f, params in (("imitator", f_imitator, physics_params), ("demonstrator", f_demo, envs.physics_params(task))):
        gap = check_true_step(models.env, params, f, jax.random.PRNGKey(1))
        print(json.dumps(dict(check=f"written-out step vs MJX, {name}", max_abs_gap=gap)), flush=True)
        if gap > 1e-3:
            raise SystemExit(f"the written-out {name} step differs from MJX's by {gap}")
    learned = models.cost.init(jax.random.PRNGKey(args.seed))
    policy = MPCParams(dyn=None, cost=learned, bc=None, ns=None, obs_stats=fit_stats(obs_flat),
                       gamma=jnp.float32(0.0), action_weight=jnp.float32(hparams.action_weight),
                       dyn_demo=None)
    bc_models = models._replace(config=dataclasses.replace(config, algo="bc"))

    runs = []
    for variant in variants:
        if variant in ("oracle-value", "oracle-density"):
            extra = dict(value_discount=args.value_discount)
            rewards = None
            if variant == "oracle-density":
                rewards = demo_density(demos, args.density_bandwidth, jax.random.PRNGKey(args.seed))
                extra["density_bandwidth"] = args.density_bandwidth
                # how far the reward-free "reward" agrees with the task's (a check, not an input)
                extra["density_reward_corr"] = float(np.corrcoef(rewards.ravel(), np.asarray(demos.rewards).ravel())[0, 1])
            value_fn, rmse = fit_demo_value(demos, args.value_discount, jax.random.PRNGKey(args.seed), rewards)
            extra["value_rmse"] = rmse
            print(json.dumps(dict(check=f"{variant}: value fit", **extra)), flush=True)
            runs += [(variant, with_terminal_value(models, value_fn, w), dict(value_weight=w, **extra))
                     for w in value_weights]
        else:
            runs.append((variant, bc_models if variant == "expert" else models, {}))
    for variant, run_models, extra in runs:
        t0 = time.time()
        fn = compiled(run_models).evaluate
        returns = np.asarray(fn(key, policy, physics_params, args.episodes, args.length))
        rec = dict(variant=variant, **extra, physics=physics, horizon=config.horizon,
                   ilqr_iterations=config.ilqr_iterations, action_weight=float(hparams.action_weight),
                   mean=float(returns.mean()), relative=float(returns.mean() / demo_ret),
                   returns=returns.round(1).tolist(), seed=args.seed,
                   key=key_seed, episodes=args.episodes,
                   length=args.length, wall_s=round(time.time() - t0, 1), overrides=overrides,
                   device=str(jax.devices()[0].device_kind), jax=jax.__version__)
        line = json.dumps(rec)
        print(line, flush=True)
        if args.out:
            with open(args.out, "a") as fh:
                fh.write(line + "\n")


if __name__ == "__main__":
    main()
