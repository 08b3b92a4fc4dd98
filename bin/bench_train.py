#!/usr/bin/env python3
"""Times GAN-MPC training: initialisation, one iteration, a whole run and the evaluation,
with compile times apart from run times.

Usage:
    python bin/bench_train.py --task pendulum                       # the paper's configuration
    python bin/bench_train.py --task pendulum --iterations 2 --eval-episodes 10
    python bin/bench_train.py --task pendulum --preset smoke

Without shipped demonstrations (or --demos), a temporary demonstrator stands in: a fixed
feedback policy recorded on the task, labelled as such in the output. Timings do not depend on
the demonstrator's quality.

Each stage is reported on stderr as it ends, and with --json the figures so far are written after
every stage ("complete": false until the evaluation is timed), so a run cut short keeps what it measured.
"""

from __future__ import annotations

import argparse
import datetime
import json
import pathlib
import sys
import tempfile
import time

import jax
import numpy as np


def _timed(fn, *args):
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn(*args))
    return out, time.perf_counter() - t0


def _say(t_start: float, text: str) -> None:
    print(f"[{time.perf_counter() - t_start:7.1f}s] {text}", file=sys.stderr, flush=True)


def _value(text: str):
    for typ in (int, float):
        try:
            return typ(text)
        except ValueError:
            pass
    return text


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="pendulum")
    p.add_argument("--algo", default="gan-mpc")
    p.add_argument("--preset", default="paper")
    p.add_argument("--demos", type=pathlib.Path)
    p.add_argument("--iterations", type=int, help="iterations to time (default: the config's n_mpc)")
    p.add_argument("--eval-episodes", type=int, help="default: the config's (paper: 50)")
    p.add_argument("--physics", default="pole_mass=2", help="imitator physics, e.g. pole_mass=2")
    p.add_argument("--set", default="", help="static settings, e.g. mpc_guess=warm,ilqr_cost_tol=1e-4,"
                   "ilqr_line_search=backtracking")
    p.add_argument("--compile-cache", type=pathlib.Path, help="JAX's persistent compilation cache folder (as the "
                   "CLI's --compile-cache); run twice to time a second process's compile")
    p.add_argument("--json", type=pathlib.Path, help="also write the figures here")
    args = p.parse_args(argv)
    t_start = time.perf_counter()
    if args.compile_cache:
        from ganmpc_jax.cli import use_compile_cache

        use_compile_cache(args.compile_cache)

    from ganmpc_jax import config as config_lib, demos as demos_lib, envs
    from ganmpc_jax.agent import make_models
    from ganmpc_jax.train import demo_data, evaluate, init_state, policy_of, train_step

    physics = {k: (float(v) if k != "broken_ankle" else v) for k, v in
               (kv.split("=") for kv in args.physics.split(",") if kv)}
    overrides = {}
    for item in filter(None, args.set.split(",")):
        k, v = item.split("=")
        overrides[k] = _value(v)
    cfg, hp = config_lib.resolve(args.task, args.algo, args.preset, overrides, physics=physics)
    demo_note = "shipped"
    if args.demos:
        d = demos_lib.load(args.task, args.demos)
        demo_note = str(args.demos)
    elif demos_lib.default_path(args.task).is_file():
        d = demos_lib.load(args.task)
    else:
        from ganmpc_jax import recording

        _say(t_start, f"no shipped {args.task} demonstrations: recording a temporary demonstrator")
        env = envs.make(args.task)
        arrays = recording.record(env, recording.feedback_policy(env), num_episodes=cfg.num_demos, seed=0,
                                  num_steps=max(cfg.traj_len, cfg.eval_len))
        path = demos_lib.save(pathlib.Path(tempfile.mkdtemp()) / f"{args.task}.npz", arrays,
                              dict(task=args.task, algorithm="fixed-feedback-policy (temporary)"))
        d = demos_lib.load(args.task, path)
        demo_note = "temporary demonstrator (fixed feedback policy), no shipped demos yet"
    models = make_models(cfg)
    data = demo_data(d, cfg)
    ph = envs.physics_params(args.task, **physics)
    iters = args.iterations or cfg.n_mpc
    episodes = args.eval_episodes or cfg.eval_episodes
    t_all = time.perf_counter()
    res = dict(task=args.task, algo=args.algo, preset=args.preset, overrides=overrides, physics=physics, demos=demo_note,
               iterations=iters, n_mpc=cfg.n_mpc, eval_episodes=episodes, eval_len=cfg.eval_len,
               device=str(jax.devices()[0].device_kind), platform=jax.default_backend(), jax=jax.__version__,
               date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
               command="python bin/bench_train.py " + " ".join(argv if argv is not None else sys.argv[1:]),
               complete=False)

    def stage(text: str, **figures) -> None:
        res.update(figures, total_s=time.perf_counter() - t_all)
        _say(t_start, text)
        if args.json:
            args.json.write_text(json.dumps(res, indent=1))

    _say(t_start, f"{args.task} {args.algo} ({args.preset}), {physics}, demos: {demo_note}; on {res['device']}")
    init_fn = jax.jit(lambda k, h, dd: init_state(k, models, h, dd))
    key = jax.random.PRNGKey(0)
    t0 = time.perf_counter()
    init_c = init_fn.lower(key, hp, data).compile()
    init_compile = time.perf_counter() - t0
    state, init_run = _timed(init_c, key, hp, data)
    stage(f"initialisation: compile {init_compile:.1f} s, run {init_run:.2f} s",
          init_compile_s=init_compile, init_run_s=init_run)

    step_fn = jax.jit(lambda s, h, p_, dd: train_step(s, models, h, p_, dd))
    t0 = time.perf_counter()
    step_c = step_fn.lower(state, hp, ph, data).compile()
    step_compile = time.perf_counter() - t0
    stage(f"training iteration compiled in {step_compile:.1f} s", step_compile_s=step_compile)
    times = []
    for i in range(iters):
        (state, metrics), dt = _timed(step_c, state, hp, ph, data)
        times.append(dt)
        stage(f"iteration {i + 1}/{iters}: {dt:.2f} s", step_s=times, step_median_s=float(np.median(times)))

    eval_fn = jax.jit(lambda k, pol, p_: evaluate(k, models, pol, p_, episodes=episodes, length=cfg.eval_len))
    pol = policy_of(state, hp)
    t0 = time.perf_counter()
    eval_c = eval_fn.lower(key, pol, ph).compile()
    eval_compile = time.perf_counter() - t0
    stage(f"evaluation ({episodes} x {cfg.eval_len}) compiled in {eval_compile:.1f} s", eval_compile_s=eval_compile)
    returns, eval_run = _timed(eval_c, key, pol, ph)
    total = time.perf_counter() - t_all
    res.update(eval_run_s=eval_run, total_s=total,
               total_extrapolated_s=total + (cfg.n_mpc - iters) * float(np.median(times)),
               mean_return=float(np.mean(returns)), complete=True)
    _say(t_start, f"evaluation: {eval_run:.2f} s")
    print(f"| stage | compile (s) | run (s) |\n|---|---|---|\n"
          f"| init (pre-training) | {init_compile:.1f} | {init_run:.2f} |\n"
          f"| one iteration (median of {iters}) | {step_compile:.1f} | {res['step_median_s']:.2f} |\n"
          f"| evaluation ({episodes} x {cfg.eval_len}) | {eval_compile:.1f} | {eval_run:.2f} |\n"
          f"| whole run, {iters} of {cfg.n_mpc} iterations, compile included | | {total:.1f} |\n"
          f"| whole run extrapolated to {cfg.n_mpc} iterations | | {res['total_extrapolated_s']:.1f} |")
    print(json.dumps(res))
    if args.json:
        args.json.write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
