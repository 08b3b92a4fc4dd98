#!/usr/bin/env python
"""Where does a GAN-MPC imitator lose reward? Each part measured apart, after initialisation.

For one task and imitator physics this pre-trains the models (Algorithm 1's initialisation, as
``ganmpc-jax train`` does), then measures on TRAINING seeds (evaluation seeds stay for the tables):

  * ``bc``          the BC policy alone (the MPC's initial guess);
  * ``mpc-track``   the MPC with the engineered cost only (learned term's weight forced to ~0):
                    iLQR over the learned dynamics towards N_Psi's targets;
  * ``mpc-init``    the MPC as the GAN starts it (learned terminal term at its initial weight);
  * ``bc-gainK``    the BC action times K, clipped to the limits (a probe, not a method: what a
                    one-step inverse-dynamics imitator of a body with 1/K of the control authority
                    would do);
  * the learned dynamics' open-loop error on the imitator's own transitions (BC episodes in the
    imitator's env): normalised RMSE after 1, 5 and H steps of the recorded actions.

Each policy is rolled out for ``--episodes`` x ``--length`` steps in the real MJX env of the
imitator. Prints one JSON line per measurement (and a summary), e.g.

    python bin/diagnose.py --task pendulum --physics pole_mass=3 --episodes 8

``--disc-probe RUN_DIR`` asks instead whether the GAN's data carry any signal: for a trained run it
fits a FRESH discriminator (Adam, ``--probe-lr``, ``--probe-steps``, R1 weight ``--probe-r1``) to tell demonstrator windows of
P states from (a) the generator's windows in the learned model from the same first states, and (b)
windows of the imitator's own episodes in the real env (the replay set), and reports the accuracy
on held-out windows. Chance (0.5) on (a) means no discriminator can give the generator a gradient.

    python bin/diagnose.py --disc-probe runs/p3

``--learned-effect RUN_DIR`` asks whether a trained run's learned terminal term changes what the MPC
does: it plans from ``--probe-states`` states (half the demonstrator's, half the imitator's own, from
the run's replay set) with the trained cost and again with the learned term removed (the terminal
MLP's output layer zeroed, so ``alpha * learned = 0``; every other term and weight unchanged), and
reports how far the first actions and the plans move and what share of the optimal plan cost the
learned term makes, and how far the plans move from their start state with and without the term
(normalised RMS: does the learned term hold the system still?). A first-action change of ~0 means
the GAN (or L2) cost training has not changed a decision.

    python bin/diagnose.py --learned-effect runs/p4

``--learned-ablation RUN_DIR`` asks the same in closed loop: it evaluates the trained policy and the
same policy with the learned term removed (as above) on the same ``--episodes`` x ``--length``
episodes of the run's imitator (evaluation key ``500_000 + the run's seed``, a tuning key apart from
the tables' evaluation seeds), and reports both relative rewards (where the demonstrator's return
over ``--length`` steps is positive) and the per-episode differences of return.

    python bin/diagnose.py --learned-ablation runs/cheetah_gan-mpc_s100 --episodes 8
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax import config as cfg_lib, demos as demos_lib, envs
from ganmpc_jax.agent import env_rollouts, make_models
from ganmpc_jax.train import compiled, demo_data, policy_of


def _physics(text):
    out = {}
    for item in filter(None, (text or "").split(",")):
        k, v = item.split("=")
        out[k] = v if k == "broken_ankle" else float(v)
    return out


def dynamics_error(models, policy, obs, actions, horizons):
    """Normalised RMSE of the learned model rolled open-loop along recorded (obs, actions)."""
    stats = policy.obs_stats
    E, T1, n = obs.shape
    T = T1 - 1
    H = max(horizons)
    starts = jnp.arange(0, T - H, 7)

    def from_start(ep, t0):
        acts = jax.lax.dynamic_slice_in_dim(actions[ep], t0, H)
        def step(x, u):
            nxt = models.dynamics.apply(policy.dyn, x, u)
            return nxt, nxt
        _, xs = jax.lax.scan(step, obs[ep, t0], acts)
        true = jax.lax.dynamic_slice_in_dim(obs[ep], t0 + 1, H)
        return (xs - true) / stats.std

    errs = jax.vmap(lambda ep: jax.vmap(lambda t0: from_start(ep, t0))(starts))(jnp.arange(E))
    errs = np.asarray(errs)  # (E, S, H, n)
    return {f"dyn_rmse_{h}": float(np.sqrt(np.mean(errs[:, :, h - 1] ** 2))) for h in horizons}


def _gain_evaluate(models, gain):
    """``evaluate(key, policy, physics, episodes, length)`` of the policy ``clip(gain * pi_BC(s))``.

    Not a method: a probe of what a BC policy would need for a heavier body. Where the imitator is
    the demonstrator with its control authority divided by ``k`` (a pendulum whose mass, hence
    inertia and gravity torque, is ``k`` times larger), ``gain = k`` reproduces the demonstrator's
    accelerations until the torque limit: the action a one-step inverse-dynamics imitator takes.
    """
    env = models.env

    def evaluate(key, policy, physics, episodes, length):
        def episode(k):
            def step(s, _):
                a = jnp.clip(gain * models.policy.apply(policy.bc, s.obs), -1.0, 1.0)
                nxt = env.step(s, a, physics=physics)
                return nxt, nxt.reward

            return jax.lax.scan(step, env.reset(k, physics=physics), None, length=length)[1].sum()

        return jax.vmap(episode)(jax.random.split(key, episodes))

    return jax.jit(evaluate, static_argnums=(3, 4))


def disc_probe(run_dir, lr, steps, seed=0, r1=0.0):
    import optax

    from ganmpc_jax import losses
    from ganmpc_jax.agent import make_generator
    from ganmpc_jax.runs import load_state
    from ganmpc_jax.train import _demo_windows

    _, models, hparams, _, data, step, state = load_state(run_dir)
    cfg = models.config
    P = cfg.gen_len
    policy = policy_of(state, hparams)
    k_win, k_init, k_test, k_buf = jax.random.split(jax.random.PRNGKey(seed), 4)
    real, _ = _demo_windows(k_win, data, 2 * cfg.batch_size, P)
    fake = jax.jit(jax.vmap(make_generator(models), in_axes=(None, 0)))(policy, real[:, 0])[0]
    count = int(state.buffer_count)
    buf = state.buffer_obs[:count]
    r = jax.random.randint(k_buf, (2 * cfg.batch_size,), 0, count)
    t = jax.random.randint(jax.random.fold_in(k_buf, 1), (2 * cfg.batch_size,), 0, cfg.traj_len - P + 2)
    env_windows = jax.vmap(lambda i, j: jax.lax.dynamic_slice_in_dim(buf[i], j, P))(r, t)
    out = {"run": str(run_dir), "checkpoint": step, "P": P, "lr": lr, "steps": steps, "r1": r1}
    half = cfg.batch_size
    for name, other in (("generator", fake), ("imitator_env", env_windows)):
        disc = models.discriminator.init(k_init, policy.obs_stats, jnp.asarray(models.mask))
        opt = optax.adam(lr)
        batch = losses.DiscriminatorBatch(real[:half], other[:half])
        test = losses.DiscriminatorBatch(real[half:], other[half:])

        @jax.jit
        def fit(disc):
            def body(carry, _):
                d, o = carry
                g = jax.grad(lambda p: losses.discriminator_loss(p, batch, models.discriminator, r1)[0])(d)
                u, o = opt.update(g, o, d)
                return (optax.apply_updates(d, u), o), None
            return jax.lax.scan(body, (disc, opt.init(disc)), None, length=steps)[0][0]

        disc = fit(disc)
        _, m_train = losses.discriminator_loss(disc, batch, models.discriminator, r1)
        _, m_test = losses.discriminator_loss(disc, test, models.discriminator, r1)
        gap = float(jnp.sqrt(jnp.mean(((batch.real - batch.fake)
                                       / policy.obs_stats.std) ** 2)))
        out[name] = dict(train_accuracy=float(m_train["disc_accuracy"]), test_accuracy=float(m_test["disc_accuracy"]),
                         test_real_prob=float(m_test["disc_real_prob"]), test_fake_prob=float(m_test["disc_fake_prob"]),
                         normalised_rms_gap_to_real=gap)
    print(json.dumps(out), flush=True)


def effect_plans(run_dir, num_states, seed=0, step=None):
    """Plans of a trained MPC run with and without its learned term, for ``--learned-effect``.

    Draws ``num_states // 2`` demonstrator states and the rest from the run's replay set (as
    training draws them, ``train._replay_states``; none at checkpoint 0), plans from each with the
    trained cost and with the learned term removed. Returns ``(head, std, sets)``: the run's
    description, the observation std, and ``[(name, starts, trained_plan, ablated_plan), ...]``.
    """
    from ganmpc_jax.agent import make_planner
    from ganmpc_jax.models import without_learned_term
    from ganmpc_jax.runs import load_state
    from ganmpc_jax.train import _demo_windows, _replay_states

    _, models, hparams, _, data, step, state = load_state(run_dir, step)
    if models.config.algo == "bc":
        raise SystemExit(f"{run_dir}: a bc run plans nothing; --learned-effect needs an MPC run")
    policy = policy_of(state, hparams)
    k_win, k_buf = jax.random.split(jax.random.PRNGKey(seed))
    half = num_states // 2
    demo_starts = _demo_windows(k_win, data, half, 1)[0][:, 0]
    count = int(state.buffer_count)  # 0 at checkpoint 0: no imitator states yet
    sets = [("demonstrator_states", demo_starts)]
    if count:
        sets.append(("imitator_states", _replay_states(k_buf, state.buffer_obs, count, num_states - half)))
    plan = jax.jit(jax.vmap(make_planner(models), in_axes=(None, 0)))
    ablated = policy._replace(cost=without_learned_term(policy.cost))
    head = {"run": str(run_dir), "checkpoint": step, "algo": models.config.algo,
            "alpha": float(jax.nn.sigmoid(policy.cost.alpha_logit))}
    return head, policy.obs_stats.std, [(name, starts, plan(policy, starts), plan(ablated, starts))
                                        for name, starts in sets]


def learned_effect(run_dir, num_states, seed=0, step=None):
    out, std, sets = effect_plans(run_dir, num_states, seed, step)

    def motion(xs):  # how far the plans move from their start states: normalised RMS, mean over states
        return float(np.sqrt(np.mean(np.asarray((xs - xs[:, :1]) / std) ** 2, axis=(1, 2))).mean())

    for name, starts, a, b in sets:
        du = np.abs(np.asarray(a.us[:, 0] - b.us[:, 0])).max(axis=-1)
        dx = np.sqrt(np.mean(np.asarray((a.xs - b.xs) / std) ** 2, axis=(1, 2)))
        share = np.asarray((a.cost - b.cost) / np.maximum(np.abs(a.cost), 1e-12))
        out[name] = dict(states=int(starts.shape[0]), first_action_change_mean=float(du.mean()),
                         first_action_change_max=float(du.max()), share_changed_over_0_05=float((du > 0.05).mean()),
                         plan_rms_change_normalised=float(dx.mean()),
                         learned_share_of_plan_cost=float(np.median(share)),
                         plan_motion_normalised=motion(a.xs), plan_motion_without_learned=motion(b.xs))
    print(json.dumps(out), flush=True)


def learned_ablation(run_dir, episodes, length, step=None):
    """Closed-loop returns of a trained MPC run with and without its learned term, paired by episode."""
    from ganmpc_jax.models import without_learned_term
    from ganmpc_jax.runs import load_state

    resolved, models, hparams, physics_params, data, step, state = load_state(run_dir, step)
    if models.config.algo == "bc":
        raise SystemExit(f"{run_dir}: a bc run has no learned cost; --learned-ablation needs an MPC run")
    policy = policy_of(state, hparams)
    seed = int(resolved.get("seed", 0))
    key = jax.random.PRNGKey(500_000 + seed)
    demo_ret = float(data.demo_return)
    evaluate = compiled(models).evaluate
    out = {"run": str(run_dir), "checkpoint": step, "algo": models.config.algo, "seed": seed,
           "eval_key": 500_000 + seed, "episodes": episodes, "length": length,
           "alpha": float(jax.nn.sigmoid(policy.cost.alpha_logit))}
    returns = {}
    for name, pol in (("trained", policy), ("without_learned", policy._replace(cost=without_learned_term(policy.cost)))):
        t0 = time.time()
        returns[name] = np.asarray(evaluate(key, pol, physics_params, episodes, length), np.float64)
        out[name] = dict(relative=float(returns[name].mean() / demo_ret) if demo_ret > 0 else None,
                         returns=returns[name].round(1).tolist(), wall_s=round(time.time() - t0, 1))
    diff = returns["trained"] - returns["without_learned"]  # returns, paired by episode
    out["trained_minus_without"] = dict(mean_return=float(diff.mean()), std_return=float(diff.std()),
                                        relative=float(diff.mean() / demo_ret) if demo_ret > 0 else None,
                                        episodes_higher=int((diff > 0).sum()), episodes_lower=int((diff < 0).sum()))
    print(json.dumps(out), flush=True)


class Pretrained(NamedTuple):
    config: Any
    hparams: Any
    data: Any
    models: Any  # GAN-MPC's, with the MPC policy
    bc_models: Any  # the same settings with ``algo="bc"``: the BC policy alone
    policy: Any
    physics: dict
    physics_params: Any  # the imitator's env parameters
    init_s: float  # wall seconds of the pre-training (compile included)


def pretrained(task, seed, physics=None, overrides=None) -> Pretrained:
    """Algorithm 1's initialisation for one training seed, as ``ganmpc-jax train`` does it (paper
    preset, GAN-MPC), and what the measurements need around it."""
    physics, overrides = dict(physics or {}), dict(overrides or {})
    config, hparams = cfg_lib.resolve(task, "gan-mpc", "paper", overrides, physics=physics)
    data = demo_data(demos_lib.load(task), config)
    models = make_models(config)
    t0 = time.time()
    state = jax.block_until_ready(compiled(models).init(jax.random.PRNGKey(seed), hparams, data))
    return Pretrained(config, hparams, data, models, make_models(config.__class__(**{**config.__dict__, "algo": "bc"})),
                      policy_of(state, hparams), physics, envs.physics_params(task, **physics), time.time() - t0)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    p.add_argument("--task", default="pendulum")
    p.add_argument("--physics", default="", help="e.g. pole_mass=3 (comma separated)")
    p.add_argument("--seed", type=int, default=100, help="training seed (tuning seeds: >= 100)")
    p.add_argument("--episodes", type=int, default=8)
    p.add_argument("--length", type=int, default=1000)
    p.add_argument("--set", default="", help="config overrides, e.g. ilqr_iterations=20,horizon=10")
    p.add_argument("--variants", default="bc,mpc-track,mpc-init")
    p.add_argument("--disc-probe", metavar="RUN_DIR", help="probe a trained run's GAN data instead")
    p.add_argument("--probe-lr", type=float, default=1e-3)
    p.add_argument("--probe-steps", type=int, default=500)
    p.add_argument("--learned-effect", metavar="RUN_DIR",
                   help="measure how much a trained run's learned terminal term changes its MPC's plans")
    p.add_argument("--probe-states", type=int, default=256, help="states planned from by --learned-effect")
    p.add_argument("--step", type=int, default=None, help="checkpoint of --learned-effect / --learned-ablation (default: the newest)")
    p.add_argument("--probe-r1", type=float, default=0.0, help="R1 weight of the probe's discriminator (training: 1)")
    p.add_argument("--learned-ablation", metavar="RUN_DIR",
                   help="evaluate a trained run with and without its learned terminal term on the same episodes")
    args = p.parse_args()
    if args.learned_ablation:
        return learned_ablation(args.learned_ablation, args.episodes, args.length, step=args.step)
    if args.learned_effect:
        return learned_effect(args.learned_effect, args.probe_states, step=args.step)
    if args.disc_probe:
        return disc_probe(args.disc_probe, args.probe_lr, args.probe_steps, r1=args.probe_r1)

    overrides = {}
    for item in filter(None, args.set.split(",")):
        k, v = item.split("=")
        d0 = getattr(cfg_lib.TrainConfig(), k, 0.0)
        overrides[k] = v if isinstance(d0, str) else type(d0)(float(v)) if k in cfg_lib.STATIC_KEYS else float(v)
    pre = pretrained(args.task, args.seed, _physics(args.physics), overrides)
    print(json.dumps(dict(stage="init", wall_s=round(pre.init_s, 1))), flush=True)
    config, models, bc_models, policy = pre.config, pre.models, pre.bc_models, pre.policy
    physics, physics_params = pre.physics, pre.physics_params
    demo_ret = float(pre.data.demo_return)
    eval_key = jax.random.PRNGKey(500_000 + args.seed)  # a tuning seed, apart from evaluation seeds

    results = {}
    for variant in args.variants.split(","):
        t0 = time.time()
        if variant == "bc":
            fn, pol = compiled(bc_models).evaluate, policy
        elif variant == "mpc-track":
            fn = compiled(models).evaluate
            pol = policy._replace(cost=policy.cost._replace(alpha_logit=jnp.float32(-30.0)))
        elif variant == "mpc-init":
            fn, pol = compiled(models).evaluate, policy
        elif variant.startswith("bc-gain"):  # BC's action times a gain, clipped: an inverse-dynamics probe
            fn, pol = _gain_evaluate(models, float(variant[len("bc-gain"):])), policy
        else:
            raise SystemExit(f"unknown variant {variant!r}")
        returns = np.asarray(fn(eval_key, pol, physics_params, args.episodes, args.length))
        rec = dict(variant=variant, physics=physics, mean=float(returns.mean()), std=float(returns.std()),
                   relative=float(returns.mean() / demo_ret), returns=returns.round(1).tolist(),
                   wall_s=round(time.time() - t0, 1), overrides=overrides, seed=args.seed)
        results[variant] = rec
        print(json.dumps(rec), flush=True)

    # The learned model on the imitator's own transitions (BC episodes in the imitator's env).
    obs, actions, _ = jax.jit(lambda k: env_rollouts(bc_models, policy, physics_params, k, 4, 500))(
        jax.random.PRNGKey(700_000 + args.seed))
    err = dynamics_error(models, policy, obs, actions, (1, 5, config.horizon))
    print(json.dumps(dict(stage="dynamics_on_imitator_bc_episodes", physics=physics, **err)), flush=True)
    print("summary: " + ", ".join(f"{k} {v['relative']:.3f}" for k, v in results.items()), flush=True)


if __name__ == "__main__":
    main()
