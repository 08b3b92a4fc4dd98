#!/usr/bin/env python
"""Benchmark `ganmpc_jax.mpc.ilqr` on batches of cheetah-shaped MPC problems.

Problems as in the paper's cheetah: n = 17, m = 6, H = 10, MLP dynamics 4 x 200 (x + net([x, u])),
a stage cost 0.01 |u|^2 + |x - g|^2 and a learned terminal cost |MLP(x)|^2 with 4 x 128, controls
in [-1, 1]. For each batch size it times (compile separately, then the median of --repeats runs):

  * ours:      jit(vmap(ilqr)) with the bounds in the backward pass;
  * ours grad: jit(value_and_grad) of a loss of the batch's trajectories with respect to the
               terminal cost's parameters (shared across the batch), implicit gradients;
  * naive:     a plain prototype in the same run: vmapped lax.scan, jax.hessian of the cost, 8
               line-search steps always evaluated, controls clipped instead of a box QP, gradients
               by unrolling autodiff.

Prints a markdown table with the device, versions and date. Self-contained: only jax, numpy and
this package. Example (CPU, small):

    python bin/bench_ilqr.py --batches 1,64 --repeats 3
    python bin/bench_ilqr.py --problem pendulum --batches 1,64
    python bin/bench_ilqr.py --batches 1,64,1024,4096          # on a GPU
"""

from __future__ import annotations

import argparse
import datetime
import platform
import statistics
import time

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax import mpc

PROBLEMS = {"cheetah": (17, 6), "pendulum": (3, 1)}


def _mlp_init(key, sizes, scale=1.0):
    params = []
    for k, (a, b) in zip(jax.random.split(key, len(sizes) - 1), zip(sizes[:-1], sizes[1:])):
        params.append((scale * jax.random.normal(k, (a, b)) / np.sqrt(a), jnp.zeros((b,))))
    return params


def _mlp(params, z):
    for w, b in params[:-1]:
        z = jax.nn.relu(z @ w + b)
    w, b = params[-1]
    return z @ w + b


def make_problem(n: int, m: int, horizon: int, key):
    k_dyn, k_cost = jax.random.split(key)
    dyn_params = _mlp_init(k_dyn, [n + m, 200, 200, 200, 200, n], scale=0.5)
    cost_params = {"net": _mlp_init(k_cost, [n, 128, 128, 128, 128, n], scale=0.5), "goal": jnp.zeros((n,))}

    def dynamics(x, u, t, p):
        return x + 0.1 * _mlp(p, jnp.concatenate([x, u]))

    def cost(x, u, t, p):
        stage = 0.01 * jnp.sum(u**2) + jnp.sum((x - p["goal"]) ** 2)
        terminal = jnp.sum(_mlp(p["net"], x) ** 2) + jnp.sum((x - p["goal"]) ** 2)
        return jnp.where(t == horizon, terminal, stage)

    return cost, dynamics, cost_params, dyn_params


# ------------------------------------------------------------------------------------------------
# The naive baseline: what one writes first.


def naive_ilqr(cost, dynamics, x0, us, cp, dp, num_iterations, alphas=tuple(0.5**i for i in range(8)), reg=1e-3):
    horizon, m = us.shape
    ts = jnp.arange(horizon)

    def roll(us_, xs_ref=None, k=None, gain=None, alpha=0.0):
        def step(x, inp):
            u, t, x_ref, k_t, g_t = inp
            u = jnp.clip(u + alpha * k_t + g_t @ (x - x_ref), -1.0, 1.0)
            return dynamics(x, u, t, dp), (x, u)

        xs_ref = jnp.zeros((horizon + 1, x0.shape[0])) if xs_ref is None else xs_ref
        k = jnp.zeros_like(us_) if k is None else k
        gain = jnp.zeros((horizon, m, x0.shape[0])) if gain is None else gain
        x_T, (xs, us_new) = jax.lax.scan(step, x0, (us_, ts, xs_ref[:-1], k, gain))
        return jnp.concatenate([xs, x_T[None]]), us_new

    def total(xs, us_):
        return jnp.sum(jax.vmap(cost, (0, 0, 0, None))(xs[:-1], us_, ts, cp)) + cost(xs[-1], jnp.zeros(m), horizon, cp)

    def iteration(carry, _):
        xs, us_, j = carry
        a, b = jax.vmap(jax.jacfwd(dynamics, (0, 1)), (0, 0, 0, None))(xs[:-1], us_, ts, dp)
        gx, gu = jax.vmap(jax.grad(cost, (0, 1)), (0, 0, 0, None))(xs[:-1], us_, ts, cp)
        (hxx, hxu), (hux, huu) = jax.vmap(jax.hessian(cost, (0, 1)), (0, 0, 0, None))(xs[:-1], us_, ts, cp)
        vx = jax.grad(cost)(xs[-1], jnp.zeros(m), horizon, cp)
        vxx = jax.hessian(cost)(xs[-1], jnp.zeros(m), horizon, cp)

        def back(c, inp):
            vx, vxx = c
            a, b, gx, gu, hxx, hux, huu = inp
            qx, qu = gx + a.T @ vx, gu + b.T @ vx
            qxx, quu, qux = hxx + a.T @ vxx @ a, huu + b.T @ vxx @ b + reg * jnp.eye(m), hux + b.T @ vxx @ a
            k, gain = -jnp.linalg.solve(quu, qu), -jnp.linalg.solve(quu, qux)
            vx = qx + gain.T @ quu @ k + gain.T @ qu + qux.T @ k
            vxx = qxx + gain.T @ quu @ gain + gain.T @ qux + qux.T @ gain
            return (vx, 0.5 * (vxx + vxx.T)), (k, gain)

        _, (k, gain) = jax.lax.scan(back, (vx, vxx), (a, b, gx, gu, hxx, hux, huu), reverse=True)
        cand = jax.vmap(lambda al: roll(us_, xs, k, gain, al))(jnp.asarray(alphas))
        costs = jax.vmap(total)(*cand)
        best = jnp.argmin(costs)
        better = costs[best] < j
        pick = lambda new, old: jnp.where(better, new, old)
        return (pick(cand[0][best], xs), pick(cand[1][best], us_), pick(costs[best], j)), None

    xs, us = roll(us)
    (xs, us, j), _ = jax.lax.scan(iteration, (xs, us, total(xs, us)), None, length=num_iterations)
    return xs, us, j


# ------------------------------------------------------------------------------------------------


def _time(fn, args, repeats):
    t0 = time.perf_counter()
    compiled = jax.jit(fn).lower(*args).compile()
    compile_s = time.perf_counter() - t0
    jax.block_until_ready(compiled(*args))  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        times.append(time.perf_counter() - t0)
    return statistics.median(times), compile_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--problem", choices=sorted(PROBLEMS), default="cheetah")
    parser.add_argument("--batches", default="1,64,1024,4096", help="comma-separated batch sizes")
    parser.add_argument("--horizon", type=int, default=10)
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--unroll", type=int, default=1, help="lax.scan unroll over time (ours)")
    parser.add_argument("--hessian", choices=["gauss_newton", "exact"], default="gauss_newton")
    parser.add_argument("--jacobian", choices=["fwd", "rev"], default="rev", help="dynamics Jacobians (ours)")
    parser.add_argument("--vmap-time", action="store_true", help="ours: vmap the cost over a traced t")
    parser.add_argument("--no-grad", action="store_true", help="skip the gradient timings")
    parser.add_argument("--no-baseline", action="store_true", help="skip the naive baseline")
    parser.add_argument("--x64", action="store_true")
    args = parser.parse_args()
    if args.x64:
        jax.config.update("jax_enable_x64", True)

    n, m = PROBLEMS[args.problem]
    horizon, iters = args.horizon, args.iterations
    cost, dynamics, cp, dp = make_problem(n, m, horizon, jax.random.PRNGKey(0))

    def ours(x0s, cp_, dp_):
        solve = lambda x0: mpc.ilqr(
            cost, dynamics, x0, jnp.zeros((horizon, m)), cp_, dp_, num_iterations=iters, u_min=-1.0, u_max=1.0,
            unroll=args.unroll, hessian=args.hessian, jacobian=args.jacobian, concrete_time=not args.vmap_time,
        )
        return jax.vmap(solve)(x0s)

    def ours_loss(cp_, x0s, dp_):
        res = ours(x0s, cp_, dp_)
        return jnp.mean(jnp.sum(res.xs**2, axis=(-1, -2))) + jnp.mean(res.cost)

    def naive(x0s, cp_, dp_):
        return jax.vmap(lambda x0: naive_ilqr(cost, dynamics, x0, jnp.zeros((horizon, m)), cp_, dp_, iters))(x0s)

    def naive_loss(cp_, x0s, dp_):
        xs, _, j = naive(x0s, cp_, dp_)
        return jnp.mean(jnp.sum(xs**2, axis=(-1, -2))) + jnp.mean(j)

    rows = []
    for batch in [int(b) for b in args.batches.split(",")]:
        x0s = 0.5 * jax.random.normal(jax.random.PRNGKey(batch), (batch, n))
        row = {"batch": batch}
        row["solve"], row["solve_compile"] = _time(ours, (x0s, cp, dp), args.repeats)
        res = jax.jit(ours)(x0s, cp, dp)
        row["converged"] = float(jnp.mean(res.converged))
        row["cost"] = float(jnp.mean(res.cost))
        if not args.no_grad:
            row["grad"], row["grad_compile"] = _time(jax.value_and_grad(ours_loss), (cp, x0s, dp), args.repeats)
        if not args.no_baseline:
            row["naive"], row["naive_compile"] = _time(naive, (x0s, cp, dp), args.repeats)
            row["naive_cost"] = float(jnp.mean(jax.jit(naive)(x0s, cp, dp)[2]))
            if not args.no_grad:
                row["naive_grad"], row["naive_grad_compile"] = _time(
                    jax.value_and_grad(naive_loss), (cp, x0s, dp), args.repeats
                )
        rows.append(row)
        print(f"# done batch {batch}", flush=True)

    dev = jax.devices()[0]
    print()
    print(f"`bin/bench_ilqr.py --problem {args.problem} --batches {args.batches} --horizon {horizon} "
          f"--iterations {iters} --repeats {args.repeats} --unroll {args.unroll} --hessian {args.hessian} --jacobian {args.jacobian}"
          f"{' --vmap-time' if args.vmap_time else ''}`")
    print()
    print(f"- date: {datetime.datetime.now().isoformat(timespec='minutes')}")
    print(f"- device: {dev.platform} / {getattr(dev, 'device_kind', '?')} ({jax.device_count()} visible); "
          f"host {platform.machine()}, {platform.processor() or '?'}")
    print(f"- jax {jax.__version__}, jaxlib {jax.lib.__version__ if hasattr(jax.lib, '__version__') else '?'}, "
          f"numpy {np.__version__}, python {platform.python_version()}")
    print(f"- problem: {args.problem} n={n} m={m} H={horizon}, {iters} iterations, bounds [-1, 1], "
          f"dtype {'float64' if args.x64 else 'float32'}")
    print()
    ms = lambda s: f"{1e3 * s:.2f}"
    head = ["batch", "ours solve ms", "solves/s", "ours grad ms", "grad/solve", "naive solve ms", "naive grad ms",
            "mean cost ours / naive", "converged", "compile s (solve, grad, naive, naive grad)"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        cells = [
            str(r["batch"]),
            ms(r["solve"]),
            f"{r['batch'] / r['solve']:.0f}",
            ms(r["grad"]) if "grad" in r else "-",
            f"{r['grad'] / r['solve']:.2f}" if "grad" in r else "-",
            ms(r["naive"]) if "naive" in r else "-",
            ms(r["naive_grad"]) if "naive_grad" in r else "-",
            f"{r['cost']:.4g} / {r['naive_cost']:.4g}" if "naive_cost" in r else f"{r['cost']:.4g}",
            f"{100 * r['converged']:.0f}%",
            ", ".join(f"{r[k]:.1f}" for k in ("solve_compile", "grad_compile", "naive_compile", "naive_grad_compile") if k in r),
        ]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
