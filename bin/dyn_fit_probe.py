"""Offline probe: which way of fitting the learned dynamics generalises best to the next episode?

Reads a trained run's replay set (its newest checkpoint: the imitator's episodes in the order the
run collected them) and replays the training loop's dynamics step alone, offline, under several
fitting recipes. Each recipe starts from a model pre-trained on the demonstrator's transitions (the
run's own pre-training, `n_pre` epochs, repeated with the run's key), then for iteration i = 1..R:
measures the model on episode i before fitting on it (the held-out error, `train.dynamics_error`,
as `dyn_heldout` / `dyn_heldout_h` in a run's metrics), then fits on episodes 1..i. The policy that
collected the episodes is the run's, whatever the recipe: this compares models on fixed data, not
closed loops (a recipe that wins here still needs table cells to show a reward).

Recipes (`--recipes`, comma separated):
  default     the library's step: n_dyn epochs a fit, Adam (lr_dyn, clip), its state carried on
  demomix     the same steps, each batch half replay, half demonstrator transitions
  wd          decoupled weight decay 1e-2 (AdamW), otherwise default
  ens5        five models (pre-trained from five keys), each fitted as default; the mean predicts
  ens5lib     the library's `dyn_ensemble=5` (one model of five members, every member fitted on the
              same batches by one Adam with the gradient clip over all five), otherwise default
  epochs20    20 epochs a fit instead of n_dyn
  lr3e-4      learning rate 3e-4, otherwise default
  noise       Gaussian input noise (0.1 std of the normalised observation) on every fine-tuning batch

Pre-training is the library's in every recipe (Adam at lr_dyn); a recipe with its own optimizer
(wd, lr3e-4) starts the fine-tuning with a fresh state of it, the others carry Adam's state on.

Usage:
  python bin/dyn_fit_probe.py RUN_DIR [--recipes default,demomix,...] [--keys K] [--out FILE.json]

Prints one row per recipe and key: the means over iterations 2..R of the held-out one-step error
(`dyn_loss` units) and 10-step open-loop error (observation stds), the one-step error's median (one
episode unlike the others can dominate the mean), and the 10-step error per iteration. `--keys K`
repeats every recipe with K keys (key 0 is the run's own; key k > 0 folds k into it), so that a
recipe's gain can be set against what the keys alone change on the same episodes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ganmpc_jax import losses, runs, train
from ganmpc_jax.models.dynamics import make_dynamics

ALL = ("default", "demomix", "wd", "ens5", "ens5lib", "epochs20", "lr3e-4", "noise")


def _optimizer(recipe: str, hparams):
    lr = 3e-4 if recipe == "lr3e-4" else float(hparams.lr_dyn)
    clip = float(hparams.clip)
    if recipe == "wd":
        return optax.chain(optax.clip_by_global_norm(clip), optax.adamw(lr, weight_decay=1e-2))
    return optax.chain(optax.clip_by_global_norm(clip), optax.adam(lr))


def _pretrain(dyn_model, data, cfg, key, optim):
    """The run's dynamics pre-training on the demonstrator's transitions (train.init_state's)."""
    N, L = data.actions.shape[:2]
    n = data.obs.shape[-1]
    obs_flat = data.obs[:, :-1].reshape(-1, n)
    next_flat = data.obs[:, 1:].reshape(-1, n)
    from ganmpc_jax.normalize import fit_transition_stats
    stats = fit_transition_stats(obs_flat, next_flat)
    k_dyn, k_fit = jax.random.split(key)
    dyn = dyn_model.init(k_dyn, stats)
    opt = optim.init(dyn)
    B = cfg.batch_size
    count = N * L
    steps = cfg.n_pre * train._steps_per_epoch(count, B)
    dyn, opt, _ = train._fit(lambda p, b: losses.dynamics_loss(p, b, dyn_model), dyn, optim, opt,
                             lambda k: train._transitions(data.obs, data.actions, jax.random.randint(k, (B,), 0, count), L),
                             k_fit, steps)
    return dyn, opt


def _ensemble_error(models, params_list, obs, actions, horizon):
    """train.dynamics_error of the mean of several single models' predictions: their networks
    stacked on a member axis make one model of ``len(params_list)`` members (models/dynamics.py),
    whose prediction is that mean. The members share the normaliser statistics (the run's)."""
    if len(params_list) == 1:
        return train.dynamics_error(models.dynamics, params_list[0], obs, actions, horizon)
    ens = make_dynamics(dataclasses.replace(models.dynamics.config, ensemble=len(params_list)))
    stacked = params_list[0]._replace(net=jax.tree.map(lambda *a: jnp.stack(a), *[p.net for p in params_list]))
    return train.dynamics_error(ens, stacked, obs, actions, horizon)


def probe(run_dir: str, recipes, log=print, n_keys: int = 1):
    resolved, models, hparams, _, data, step, state = runs.load_state(run_dir)
    cfg = models.config
    R = int(state.buffer_count)
    if R < 2:
        raise SystemExit(f"{run_dir}: its replay set holds {R} episode(s); the probe needs at least 2")
    obs_all, act_all = state.buffer_obs[:R], state.buffer_actions[:R]
    L, B, H = cfg.traj_len, cfg.batch_size, cfg.horizon
    seed = int(resolved.get("seed", 0))
    N = data.actions.shape[0]
    out = {}
    for recipe, k_index in [(r, k) for r in recipes for k in range(n_keys)]:
        key0 = jax.random.PRNGKey(seed)
        if k_index:
            key0 = jax.random.fold_in(key0, 1000 + k_index)
        t0 = time.time()
        optim = _optimizer(recipe, hparams)
        keys = jax.random.split(jax.random.fold_in(key0, 7), 5 if recipe == "ens5" else 1)
        dyn_model = models.dynamics
        if recipe == "ens5lib":
            dyn_model = make_dynamics(dataclasses.replace(models.dynamics.config, ensemble=5))
        members = [_pretrain(dyn_model, data, cfg, k, _optimizer("default", hparams)) for k in keys]
        if recipe in ("wd", "lr3e-4"):
            members = [(d, optim.init(d)) for d, _ in members]
        epochs = 20 if recipe == "epochs20" else cfg.n_dyn

        @jax.jit
        def fit(dyn, opt, key, count):
            filled = count * L

            def sample(k):
                k1, k2, k3 = jax.random.split(k, 3)
                batch = train._transitions(obs_all, act_all, jax.random.randint(k1, (B,), 0, filled), L)
                if recipe == "demomix":
                    demo = train._transitions(data.obs, data.actions, jax.random.randint(k2, (B,), 0, N * L), L)
                    half = jnp.arange(B) < B // 2
                    batch = jax.tree.map(lambda a, b: jnp.where(half.reshape((B,) + (1,) * (a.ndim - 1)), a, b), batch, demo)
                if recipe == "noise":
                    std = dyn.stats.obs.std
                    batch = batch._replace(obs=batch.obs + 0.1 * std * jax.random.normal(k3, batch.obs.shape))
                return batch

            return train._fit(lambda p, b: losses.dynamics_loss(p, b, dyn_model), dyn, optim, opt, sample, key,
                              epochs * train._steps_per_epoch(filled, B))

        err = jax.jit(lambda p, o, a: train.dynamics_error(dyn_model, p, o, a, H))
        rows = []
        for i in range(R):
            o, a = obs_all[i:i + 1], act_all[i:i + 1]
            if recipe == "ens5":
                one, hh = _ensemble_error(models, [m[0] for m in members], o, a, H)
            else:
                one, hh = err(members[0][0], o, a)
            rows.append((float(one), float(hh)))
            members = [fit(d, op, jax.random.fold_in(keys[j], 100 + i), jnp.int32(i + 1))[:2]
                       for j, (d, op) in enumerate(members)]
        one = np.array([r[0] for r in rows]); hh = np.array([r[1] for r in rows])
        name = recipe if n_keys == 1 else f"{recipe}/key{k_index}"
        out[name] = {"recipe": recipe, "key": k_index, "heldout": one.tolist(), "heldout_h": hh.tolist(),
                     "mean_heldout_2": float(one[1:].mean()), "median_heldout_2": float(np.median(one[1:])),
                     "mean_heldout_h_2": float(hh[1:].mean()), "wall_s": round(time.time() - t0, 1)}
        log(f"{name:14s} iterations 2-{R}: heldout {one[1:].mean():.4f} (median {np.median(one[1:]):.4f})  "
            f"heldout_h {hh[1:].mean():.3f}   "
            f"per iteration h: {' '.join(f'{v:.2f}' for v in hh)}  ({time.time() - t0:.0f} s)")
    return {"run": str(run_dir), "checkpoint": step, "episodes": R, "recipes": out,
            "recorded_dyn_heldout_h": _recorded(run_dir)}


def _recorded(run_dir):
    p = pathlib.Path(run_dir) / "metrics.jsonl"
    if not p.exists():
        return None
    vals = [json.loads(line).get("dyn_heldout_h") for line in p.read_text().splitlines() if line.strip()]
    return [v for v in vals if v is not None]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run_dir")
    ap.add_argument("--recipes", default=",".join(ALL))
    ap.add_argument("--keys", type=int, default=1, help="keys per recipe (default 1: the run's own)")
    ap.add_argument("--out")
    args = ap.parse_args(argv)
    recipes = [r for r in args.recipes.split(",") if r]
    bad = [r for r in recipes if r not in ALL]
    if bad:
        ap.error(f"unknown recipe(s) {bad}; allowed: {', '.join(ALL)}")
    if args.keys < 1:
        ap.error(f"--keys {args.keys}: must be at least 1")
    res = probe(args.run_dir, recipes, n_keys=args.keys)
    rec = res["recorded_dyn_heldout_h"]
    if rec:
        print("the run's own dyn_heldout_h:", " ".join(f"{v:.2f}" for v in rec))
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
