"""Cheetah: which observation dimensions carry the learned model's error and the BC episodes'
distance from the demonstrations, in the demonstrator-std units the MPC's engineered distance uses.

    python bench_notes/session24/cheetah_dims.py SEED [SEED ...]

Per training seed: pre-trains as `ganmpc-jax train` does, rolls 4 BC episodes of 500 steps in the
imitator's env (the demonstrator's body), and prints one JSON line with, per dimension, the model's
one-step normalised RMSE along them and the RMS of the episodes' normalised states, and the BC
return over 4 x 1000 steps (relative to the demonstrator).
"""

import json
import pathlib
import sys

import jax
import numpy as np

from ganmpc_jax.agent import env_rollouts
from ganmpc_jax.train import compiled

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "bin"))
from diagnose import pretrained  # noqa: E402  (bin/ is not a package)

names = ["rootz", "rooty", "bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot",
         "v_rootx", "v_rootz", "v_rooty", "v_bthigh", "v_bshin", "v_bfoot", "v_fthigh", "v_fshin", "v_ffoot"]
for seed in map(int, sys.argv[1:]):
    pre = pretrained("cheetah", seed)
    models, bc_models, policy, physics, data = pre.models, pre.bc_models, pre.policy, pre.physics_params, pre.data
    stats = policy.obs_stats
    obs, actions, _ = jax.jit(lambda k: env_rollouts(bc_models, policy, physics, k, 4, 500))(
        jax.random.PRNGKey(700_000 + seed))
    nxt = jax.vmap(jax.vmap(lambda x, u: models.dynamics.apply(policy.dyn, x, u)))(obs[:, :-1], actions)
    err = np.asarray((nxt - obs[:, 1:]) / stats.std).reshape(-1, obs.shape[-1])
    dev = np.asarray((obs - stats.mean) / stats.std).reshape(-1, obs.shape[-1])
    step = np.asarray((obs[:, 1:] - obs[:, :-1]) / stats.std).reshape(-1, obs.shape[-1])
    returns = np.asarray(compiled(bc_models).evaluate(jax.random.PRNGKey(500_000 + seed), policy, physics, 4, 1000))
    print(json.dumps(dict(
        seed=seed, bc_relative=float(returns.mean() / data.demo_return), bc_returns=returns.round(1).tolist(),
        std=dict(zip(names, np.asarray(stats.std).round(4).tolist())),
        model_rmse_1=dict(zip(names, np.sqrt((err ** 2).mean(0)).round(3).tolist())),
        step_rms=dict(zip(names, np.sqrt((step ** 2).mean(0)).round(3).tolist())),
        state_rms=dict(zip(names, np.sqrt((dev ** 2).mean(0)).round(3).tolist())))), flush=True)
