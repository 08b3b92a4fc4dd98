#!/usr/bin/env python3
"""The receding-horizon MPC's cost per decision: cold (BC guess) against warm-started solves,
with and without iLQR's convergence exit, parallel against backtracking line search, on one trained run, in one process (ratios from one run).

For each variant it evaluates the run's policy in the real env (``--episodes`` x ``--length`` steps,
vmapped, evaluation keys ``PRNGKey(--seed)``) and reports the wall time after compiling, the mean
iLQR iterations per decision and the relative reward. The parameters are the run's; only the
planner's static settings (``mpc_guess``, ``ilqr_cost_tol``, ``ilqr_line_search``) change between variants.

    python bin/bench_mpc.py runs/p3 --episodes 16
    python bin/bench_mpc.py fresh:pendulum:pole_mass=3 --length 200
    python bin/bench_mpc.py fresh:cheetah:torso_mass=2:dyn_ensemble=5 --episodes 4 --length 50 --variants bc:none:parallel
    python bin/bench_mpc.py runs/p3 --variants bc:none:parallel,warm:1e-4:backtracking --json out.json
    python bin/bench_mpc.py runs/p3 --episodes 48 --length 150 --variants bc:none:parallel:vmap,bc:none:parallel:map
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import pathlib
import platform
import time

import jax
import numpy as np


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run_dir", help="a run folder, or 'fresh:TASK:KEY=VALUE' for a policy just initialised "
                   "(Algorithm 1's pre-training, seed 100, preset paper), e.g. fresh:pendulum:pole_mass=3; a KEY that is "
                   "an integer static setting (dyn_ensemble=5) sets it instead of the physics")
    p.add_argument("--episodes", type=int, default=16)
    p.add_argument("--length", type=int, default=1000)
    p.add_argument("--seed", type=int, default=500_000, help="evaluation key (default: a tuning key, apart "
                   "from the tables' 1_000_000 + s)")
    p.add_argument("--variants", default="bc:none:parallel,warm:none:parallel,bc:1e-4:parallel,warm:1e-4:parallel,"
                   "bc:none:backtracking,warm:1e-4:backtracking",
                   help="comma-separated GUESS:TOL:SEARCH[:EPISODES] (GUESS bc|warm; TOL none or a relative cost "
                        "tolerance; SEARCH parallel|backtracking; EPISODES vmap (default)|map, "
                        "TrainConfig.episode_batching)")
    p.add_argument("--json", type=pathlib.Path)
    args = p.parse_args(argv)

    from ganmpc_jax.agent import make_models
    from ganmpc_jax.runs import load_state
    from ganmpc_jax.train import compiled, policy_of

    if args.run_dir.startswith("fresh:"):
        from ganmpc_jax import config as config_lib, demos as demos_lib, envs
        from ganmpc_jax.train import demo_data

        _, task, *kv = args.run_dir.split(":")
        pairs = [x.split("=", 1) for x in kv]
        static = {f.name for f in dataclasses.fields(config_lib.TrainConfig)}
        settings = {k: int(v) for k, v in pairs if k in static}  # integer static settings, e.g. dyn_ensemble=5
        cfg0, hparams = config_lib.resolve(task, "gan-mpc", "paper", settings)
        models0 = make_models(cfg0)
        data = demo_data(demos_lib.load(task), cfg0)
        physics = envs.physics_params(task, **{k: float(v) for k, v in pairs if k not in static})
        step, state = 0, compiled(models0).init(jax.random.PRNGKey(100), hparams, data)
    else:
        _, models0, hparams, physics, data, step, state = load_state(args.run_dir)
    policy = policy_of(state, hparams)
    demo = float(data.demo_return)
    rows = []
    for item in args.variants.split(","):
        guess, tol, search, *batching = item.split(":")
        batching = batching[0] if batching else "vmap"
        cfg = dataclasses.replace(models0.config, mpc_guess=guess, ilqr_cost_tol=None if tol == "none" else float(tol),
                                  ilqr_line_search=search, episode_batching=batching)
        fns = compiled(make_models(cfg))
        key = jax.random.PRNGKey(args.seed)
        t0 = time.perf_counter()
        states = fns.eval_start(key, physics, args.episodes)
        advance = fns.eval_advance.lower(policy, states, physics, args.length).compile()
        compile_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        states, (_, _, rewards) = jax.block_until_ready(advance(policy, states, physics))
        run_s = time.perf_counter() - t0
        returns = np.asarray(rewards).sum(axis=1)
        iters = float(np.sum(states.mpc.iterations) / np.sum(states.mpc.steps))
        row = dict(mpc_guess=guess, ilqr_cost_tol=tol, line_search=search, episodes_as=batching, compile_s=round(compile_s, 1), run_s=round(run_s, 1),
                   iterations_per_decision=round(iters, 2), relative=round(float(returns.mean()) / demo, 3),
                   relative_sem=round(float(returns.std() / np.sqrt(len(returns))) / demo, 3))
        rows.append(row)
        print(json.dumps(row), flush=True)
    base = rows[0]["run_s"]
    meta = dict(run=args.run_dir, checkpoint=step, episodes=args.episodes, length=args.length,
                ilqr_iterations=models0.config.ilqr_iterations, device=str(jax.devices()[0].device_kind),
                jax=jax.__version__, python=platform.python_version(),
                date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"))
    print(f"\n{meta}\n")
    print("| guess | cost tol | line search | episodes | run (s) | speed-up | iLQR iterations / decision | relative reward (+- s.e.) |")
    print("|---|---|---|---|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['mpc_guess']} | {r['ilqr_cost_tol']} | {r['line_search']} | {r['episodes_as']} | {r['run_s']} | {base / r['run_s']:.2f}x | "
              f"{r['iterations_per_decision']} | {r['relative']} +- {r['relative_sem']} |")
    if args.json:
        args.json.write_text(json.dumps(dict(meta, rows=rows), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
