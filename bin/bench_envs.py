#!/usr/bin/env python
"""Benchmark: environment steps per second of vmapped MJX rollouts, against dm_control on the CPU.

For each task and batch size ``B``: one jitted ``lax.scan`` of ``T`` steps of
``jax.vmap(env.step)`` over ``B`` states whose physics is a traced, stacked `PhysicsParams` (the
way variants are run), uniform random actions, from the model's reference pose ``qpos0`` (the
cheetah's settling reset is not timed). Compile time (lower + compile) is reported
separately from the run, which is the best of ``--repeats`` timed calls. The baseline is
dm_control's own ``env.step`` (C MuJoCo, one thread), measured in the same run.

Examples::

    python bin/bench_envs.py --tasks pendulum,cartpole,cheetah --batch-sizes 1,16,256 --steps 100
    python bin/bench_envs.py --batch-sizes 256,1024,4096,16384 --steps 1000     # on a GPU
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import shlex
import sys
import time
from importlib import metadata

os.environ.setdefault("MUJOCO_GL", "disable")  # dm_control's suite imports a renderer otherwise

import jax
import numpy as np

from ganmpc_jax import envs

DM_NAMES = {"cartpole": ("cartpole", "balance"), "pendulum": ("pendulum", "swingup"), "cheetah": ("cheetah", "run")}


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=",".join(envs.TASKS), help="comma-separated tasks")
    parser.add_argument("--batch-sizes", default="1,16,256", help="comma-separated batch sizes B")
    parser.add_argument("--steps", type=int, default=100, help="steps T per timed rollout")
    parser.add_argument("--repeats", type=int, default=3, help="timed calls per (task, B); the best is kept")
    parser.add_argument("--dm-steps", type=int, default=2000, help="dm_control baseline steps per task (0: skip)")
    parser.add_argument("--solver-iterations", type=int, default=None, help="optional solver cap (speed-up option)")
    parser.add_argument("--ls-iterations", type=int, default=None, help="optional line-search cap")
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args(argv)


def make_rollout(env: envs.DmControlEnv):
    """``rollout(states, actions (T, B, nu), physics) -> (final states, rewards (T, B))``, jitted."""

    def rollout(states, actions, physics):
        def body(s, a):
            s = jax.vmap(env.step)(s, a, physics)
            return s, s.reward

        return jax.lax.scan(body, states, actions)

    return jax.jit(rollout)


def bench_mjx(task: str, batch: int, steps: int, repeats: int, seed: int, options: dict) -> dict:
    env = envs.make(task, **options)
    physics = envs.stack([env.physics] * batch)
    # Start from the model's reference pose: reset's settling (200 cheetah steps) is not timed.
    qpos0 = np.tile(env.mj_model.qpos0, (batch, 1))
    states = jax.jit(jax.vmap(env.reset_to))(qpos0, np.zeros((batch, env.mj_model.nv)), physics)
    actions = jax.random.uniform(jax.random.key(seed), (steps, batch, env.action_size), minval=-1.0, maxval=1.0)
    jax.block_until_ready((states, actions))

    t0 = time.perf_counter()
    compiled = make_rollout(env).lower(states, actions, physics).compile()
    compile_s = time.perf_counter() - t0

    best = float("inf")
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        final, rewards = compiled(states, actions, physics)
        jax.block_until_ready((final, rewards))
        best = min(best, time.perf_counter() - t0)
    finite = bool(np.isfinite(np.asarray(rewards)).all())
    return {"compile_s": compile_s, "run_s": best, "steps_per_s": batch * steps / best, "finite": finite}


def bench_dm_control(task: str, steps: int, seed: int) -> float:
    """dm_control's env.step (including its Python overhead) in steps per second."""
    from dm_control import suite

    env = suite.load(*DM_NAMES[task], task_kwargs={"random": seed})
    spec = env.action_spec()
    rng = np.random.default_rng(seed)
    actions = rng.uniform(spec.minimum, spec.maximum, (steps, *spec.shape))
    env.reset()
    t0 = time.perf_counter()
    for a in actions:
        if env.step(a).last():
            env.reset()  # the reset's settling steps (cheetah) count as time but not as steps
    return steps / (time.perf_counter() - t0)


def versions() -> str:
    names = ["jax", "jaxlib", "mujoco", "mujoco-mjx", "dm-control", "brax"]
    found = []
    for n in names:
        try:
            found.append(f"{n} {metadata.version(n)}")
        except metadata.PackageNotFoundError:
            found.append(f"{n} (not installed)")
    return ", ".join(found)


def main(argv: list[str] | None = None) -> None:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    for t in tasks:
        envs.get_task(t)  # ValueError naming the allowed tasks
    batches = [int(b) for b in args.batch_sizes.split(",") if b.strip()]
    options = {k: v for k, v in (("solver_iterations", args.solver_iterations), ("ls_iterations", args.ls_iterations)) if v is not None}

    device = jax.devices()[0]
    print(f"command: python {shlex.join(['bin/bench_envs.py', *(sys.argv[1:] if argv is None else argv)])}")
    print(f"date: {datetime.datetime.now().astimezone().isoformat(timespec='seconds')}")
    print(f"device: {device.platform} {device.device_kind} (x{jax.device_count()}); host: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs")
    print(f"versions: python {platform.python_version()}, {versions()}")
    print(f"options: {options or 'dm_control solver settings'}; T = {args.steps} steps per rollout, best of {args.repeats}")
    print()
    print("| task | batch B | compile (s) | run (s) | MJX steps/s | dm_control steps/s (CPU, 1 thread) | MJX / dm_control |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for task in tasks:
        dm = bench_dm_control(task, args.dm_steps, args.seed) if args.dm_steps > 0 else float("nan")
        for b in batches:
            r = bench_mjx(task, b, args.steps, args.repeats, args.seed, options)
            flag = "" if r["finite"] else " (NaN!)"
            print(
                f"| {task} | {b} | {r['compile_s']:.1f} | {r['run_s']:.3f} | {r['steps_per_s']:,.0f}{flag} "
                f"| {dm:,.0f} | {r['steps_per_s'] / dm:.2f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
