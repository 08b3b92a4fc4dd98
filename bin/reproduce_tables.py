#!/usr/bin/env python3
"""Reproduces the paper's result tables (A.1 cartpole, A.2 pendulum, A.3 cheetah) in one command.

For each task and algorithm, every imitator of the table trains in ONE compiled call: ``train`` is
vmapped over the stacked physics of the imitators (and over seeds), then each is evaluated on 50
episodes of 1000 steps in its own physics. Prints markdown tables of the relative reward
R_imitator / R_demonstrator (mean +- std over episodes) beside the paper's numbers.

Usage:
    python bin/reproduce_tables.py                          # all tables, the paper's settings
    python bin/reproduce_tables.py --tasks pendulum --algos gan-mpc,bc
    python bin/reproduce_tables.py --tasks pendulum --preset smoke --eval-episodes 4   # a quick look

Needs demonstrations of each task (shipped, or --demos-dir holding <task>.npz).
"""

from __future__ import annotations

import argparse
import datetime
import json
import pathlib
import sys
import time

import jax
import numpy as np

# The imitators of each table, and the paper's GAN-MPC / baseline numbers for comparison.
IMITATORS = {
    "cartpole": [dict(pole_mass=1.0, cart_mass=1.0, cart_size=1.0), dict(pole_mass=3.0, cart_mass=1.0, cart_size=1.0),
                 dict(pole_mass=2.0, cart_mass=2.0, cart_size=1.5), dict(pole_mass=3.0, cart_mass=2.5, cart_size=1.5)],
    "pendulum": [dict(pole_mass=float(x)) for x in (1, 2, 3, 4)],
    "cheetah": [dict(torso_mass=m, broken_ankle=a) for m in (1.0, 1.25, 1.5, 2.0) for a in (None, "front", "back")],
}
PAPER = {  # (task, imitator index) -> {algo: (mean, std)} from Tables A.1-A.3
    "cartpole": [
        {"bc": (0.993, 0.003), "l2-mpc-sa": (0.993, 0.002), "l2-mpc-s": (0.993, 0.003), "gan-mpc": (0.994, 0.002)},
        {"bc": (0.989, 0.002), "l2-mpc-sa": (0.991, 0.003), "l2-mpc-s": (0.992, 0.004), "gan-mpc": (0.994, 0.003)},
        {"bc": (0.790, 0.158), "l2-mpc-sa": (0.793, 0.147), "l2-mpc-s": (0.794, 0.168), "gan-mpc": (0.849, 0.140)},
        {"bc": (0.522, 0.133), "l2-mpc-sa": (0.524, 0.135), "l2-mpc-s": (0.578, 0.139), "gan-mpc": (0.661, 0.118)}],
    "pendulum": [
        {"bc": (0.951, 0.109), "l2-mpc-sa": (0.967, 0.113), "l2-mpc-s": (0.966, 0.111), "gan-mpc": (0.992, 0.111)},
        {"bc": (0.696, 0.316), "l2-mpc-sa": (0.833, 0.205), "l2-mpc-s": (0.753, 0.236), "gan-mpc": (0.830, 0.230)},
        {"bc": (0.357, 0.260), "l2-mpc-sa": (0.391, 0.313), "l2-mpc-s": (0.413, 0.336), "gan-mpc": (0.553, 0.245)},
        {"bc": (0.103, 0.074), "l2-mpc-sa": (0.113, 0.076), "l2-mpc-s": (0.107, 0.076), "gan-mpc": (0.137, 0.088)}],
}
_CH = [  # cheetah, rows F1B1, F0B1 (front broken), F1B0 (back broken) per torso mass
    [(0.046, 0.026), (0.088, 0.052), (0.089, 0.046), (0.141, 0.055), (0.134, 0.055)],
    [(0.053, 0.014), (0.083, 0.059), (0.083, 0.057), (0.096, 0.044), (0.091, 0.049)],
    [(0.049, 0.021), (0.029, 0.030), (0.027, 0.021), (0.077, 0.026), (0.076, 0.022)],
    [(0.039, 0.017), (0.109, 0.046), (0.115, 0.055), (0.153, 0.059), (0.139, 0.053)],
    [(0.051, 0.026), (0.095, 0.054), (0.087, 0.060), (0.115, 0.055), (0.106, 0.052)],
    [(0.048, 0.016), (0.030, 0.020), (0.032, 0.025), (0.088, 0.017), (0.087, 0.018)],
    [(0.073, 0.020), (0.107, 0.055), (0.119, 0.073), (0.151, 0.059), (0.140, 0.061)],
    [(0.068, 0.017), (0.103, 0.061), (0.105, 0.056), (0.129, 0.044), (0.121, 0.049)],
    [(0.038, 0.023), (0.035, 0.022), (0.034, 0.025), (0.091, 0.019), (0.088, 0.018)],
    [(0.078, 0.038), (0.119, 0.062), (0.135, 0.066), (0.159, 0.055), (0.151, 0.057)],
    [(0.079, 0.028), (0.108, 0.049), (0.111, 0.059), (0.136, 0.055), (0.130, 0.059)],
    [(0.056, 0.016), (0.043, 0.026), (0.044, 0.027), (0.105, 0.021), (0.100, 0.020)],
]
PAPER["cheetah"] = [dict(zip(("bc", "l2-mpc-sa", "l2-mpc-s", "gan-mpc", "gan-mpc-partial"), row)) for row in _CH]


def _label(task, phys):
    if task == "cartpole":
        return f"P{phys['pole_mass']:g} C{phys['cart_mass']:g} D{phys['cart_size']:g}"
    if task == "pendulum":
        return f"P{phys['pole_mass']:g}"
    a = phys["broken_ankle"]
    return f"M{phys['torso_mass']:g} F{0 if a == 'front' else 1} B{0 if a == 'back' else 1}"


def run_one(task, algo, preset, demos_dir, eval_episodes, seed, log):
    from ganmpc_jax import config as config_lib, demos as demos_lib, envs
    from ganmpc_jax.agent import make_models
    from ganmpc_jax.train import demo_data, evaluate, policy_of, train

    partial = algo == "gan-mpc-partial"
    over = {"state_mask": "partial"} if partial else {}
    if eval_episodes:
        over["eval_episodes"] = eval_episodes
    cfg, hp = config_lib.resolve(task, "gan-mpc" if partial else algo, preset, over)
    path = (demos_dir / f"{task}.npz") if demos_dir else None
    data = demo_data(demos_lib.load(task, path), cfg)
    models = make_models(cfg)
    imitators = IMITATORS[task]
    physics = envs.stack([envs.physics_params(task, **{k: v for k, v in p.items() if v is not None})
                          for p in imitators])
    keys = jax.random.split(jax.random.PRNGKey(seed), len(imitators))

    def one(key, ph):
        state, _ = train(key, models, hp, ph, data)
        ret = evaluate(jax.random.fold_in(key, 1), models, policy_of(state, hp), ph,
                       episodes=cfg.eval_episodes, length=cfg.eval_len)
        return ret

    t0 = time.time()
    returns = np.asarray(jax.jit(jax.vmap(one))(keys, physics))  # (imitators, episodes)
    wall = time.time() - t0
    rel = returns / float(data.demo_return)
    log(f"{task} {algo}: {len(imitators)} imitators trained and evaluated in {wall:.0f}s (one compile)")
    return dict(mean=rel.mean(axis=1).tolist(), std=rel.std(axis=1).tolist(), wall_s=wall,
                demonstrator_return=float(data.demo_return))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tasks", default="cartpole,pendulum,cheetah")
    p.add_argument("--algos", default="bc,l2-mpc-sa,l2-mpc-s,gan-mpc", help="cheetah adds gan-mpc-partial")
    p.add_argument("--preset", default="paper")
    p.add_argument("--demos-dir", type=pathlib.Path)
    p.add_argument("--eval-episodes", type=int)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", type=pathlib.Path)
    args = p.parse_args(argv)
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    results = {}
    for task in args.tasks.split(","):
        algos = args.algos.split(",") + (["gan-mpc-partial"] if task == "cheetah" and "gan-mpc" in args.algos else [])
        results[task] = {a: run_one(task, a, args.preset, args.demos_dir, args.eval_episodes, args.seed, log)
                         for a in algos}
        print(f"\n### {task} (relative reward, ours | paper); {jax.devices()[0].device_kind}, jax {jax.__version__}, "
              f"preset {args.preset}, {datetime.date.today()}\n")
        print("| imitator | " + " | ".join(algos) + " |\n|---|" + "---|" * len(algos))
        for i, phys in enumerate(IMITATORS[task]):
            cells = []
            for a in algos:
                r = results[task][a]
                ref = PAPER[task][i].get(a)
                ref_s = f" \\| {ref[0]:.3f}" if ref else ""
                cells.append(f"{r['mean'][i]:.3f} +- {r['std'][i]:.3f}{ref_s}")
            print(f"| {_label(task, phys)} | " + " | ".join(cells) + " |")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
