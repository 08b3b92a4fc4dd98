#!/usr/bin/env python3
"""A table cell's evaluation on a CPU: all its seeds in one vmapped call (what ``reproduce`` runs
when it evaluates a cell) against one seed after another (what per-seed processes or a resumed
cell run), in one process, on the cell's own saved seeds and evaluation keys.

Both ways run the same program per episode (``compiled_eval_grid``: seeds x ``--episodes`` real-env
rollouts of ``--length`` steps with the receding-horizon MPC); only the batch differs, S x E
episodes at once against E at a time. Each is compiled first and timed apart from compiling; the
returns of the two are compared (equal up to float rounding).

    python bin/bench_seeds.py results/runs/pendulum/P3_gan-mpc_e233df83e0 --episodes 50 --length 100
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
    p.add_argument("cell_dir", type=pathlib.Path, help="a cell's folder of trained seeds (seed0/, seed1/, ...)")
    p.add_argument("--episodes", type=int, default=50, help="episodes per seed (default 50, the paper's)")
    p.add_argument("--length", type=int, default=100, help="steps per episode (default 100; the tables' 1000)")
    p.add_argument("--json", type=pathlib.Path)
    args = p.parse_args(argv)
    if args.episodes < 1 or args.length < 1:
        p.error(f"--episodes and --length must be >= 1, got {args.episodes} and {args.length}")

    from ganmpc_jax import demos as demos_lib, envs
    from ganmpc_jax.agent import make_models
    from ganmpc_jax.evaluate import eval_seed
    from ganmpc_jax.runs import load_trained, read_config, settings_of
    from ganmpc_jax.train import compiled_eval_grid, demo_data
    from ganmpc_jax.versions import versions

    folders = sorted(args.cell_dir.glob("seed*"), key=lambda f: int(f.name[4:]))
    if not folders:
        p.error(f"{args.cell_dir} holds no seed<k>/ folders")
    resolved = read_config(folders[0])
    cfg, hp, physics = settings_of(resolved)
    models = make_models(cfg)
    data = demo_data(demos_lib.load(cfg.task, resolved.get("demos")), cfg)
    saved = load_trained(folders, models, hp, data)
    if saved is None:
        p.error(f"{args.cell_dir}: not every seed folder holds trained.json")
    states = saved[0]
    seeds = [int(read_config(f)["seed"]) for f in folders]
    keys = jax.numpy.stack([jax.random.PRNGKey(eval_seed(s)) for s in seeds])
    ph = envs.physics_params(cfg.task, **physics)
    short = make_models(dataclasses.replace(cfg, eval_episodes=args.episodes, eval_len=args.length))
    run = compiled_eval_grid(short)
    n = len(seeds)

    def timed(k_idx):
        pick = np.asarray(k_idx)
        a = (keys[pick], jax.tree.map(lambda x: x[pick], states), hp, ph)
        t = time.time()
        exe = run.lower(*a).compile()
        compile_s = time.time() - t
        t = time.time()
        out = np.asarray(jax.block_until_ready(exe(*a)))
        return out, compile_s, time.time() - t

    print(f"{args.cell_dir.name}: {n} seeds x {args.episodes} episodes x {args.length} steps", flush=True)
    together, c_all, t_all = timed(list(range(n)))
    print(f"  together (one vmap of {n * args.episodes}): {t_all:.1f}s after compiling {c_all:.1f}s", flush=True)
    apart, c_one, t_apart = [], None, 0.0
    for k in range(n):
        out, c, t = timed([k])
        apart.append(out[0])
        c_one = c if c_one is None else c_one
        t_apart += t
        print(f"  seed {seeds[k]} alone (one vmap of {args.episodes}): {t:.1f}s (compiled {c:.1f}s)", flush=True)
    apart = np.stack(apart)
    decisions = n * args.episodes * args.length
    rec = dict(
        cell=str(args.cell_dir), seeds=seeds, episodes=args.episodes, length=args.length,
        together_s=t_all, apart_s=t_apart, apart_over_together=t_apart / t_all,
        ms_per_episode_decision=dict(together=1e3 * t_all / decisions, apart=1e3 * t_apart / decisions),
        compile_s=dict(together=c_all, apart_first=c_one),
        max_abs_return_diff=float(np.max(np.abs(together - apart))), mean_return=float(together.mean()),
        device=str(jax.devices()[0].device_kind), platform=platform.platform(), versions=versions(),
        date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"))
    print(f"  apart / together wall time: {rec['apart_over_together']:.2f}x "
          f"({rec['ms_per_episode_decision']['together']:.1f} against {rec['ms_per_episode_decision']['apart']:.1f} "
          f"ms per episode-decision); largest return difference {rec['max_abs_return_diff']:.3g}")
    if args.json:
        args.json.write_text(json.dumps(rec, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
