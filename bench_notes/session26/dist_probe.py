"""Cheetah: does the `track` MPC lose its BC guess because of the torso's height and pitch?

    python bench_notes/session26/dist_probe.py SEED [SEED ...]

Per training seed: pre-trains as `ganmpc-jax train` does (bin/diagnose.py's `pretrained`), then
rolls 4 episodes of 1000 steps in the imitator's env (the demonstrator's body) on the tuning keys
`500_000 + seed` with
  * `bc`        the BC policy alone;
  * `track`     the MPC with the engineered `track` cost only (learned term's weight ~0), as the
                tables' cell starts it;
  * `no_hp`     the same with rootz and rooty (torso height and pitch, demonstrator stds 0.017 m
                and 0.06 rad) dropped from the distance;
  * `no_hp_v`   the same with their velocities (v_rootz, v_rooty) dropped as well, where the
                learned model's one-step error on BC episodes is 15-19 stds (session 24).
The dropped entries are zeros in `Models.mask` (the distance is `|mask * (z(x) - z(g))|^2`); the
learned term is off, so the mask's other uses (the discriminator, the net's target input) play no
part. Prints one JSON line per seed and variant.
"""

import json
import pathlib
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax.train import compiled

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "bin"))
from diagnose import pretrained  # noqa: E402  (bin/ is not a package)

NAMES = ["rootz", "rooty", "bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot",
         "v_rootx", "v_rootz", "v_rooty", "v_bthigh", "v_bshin", "v_bfoot", "v_fthigh", "v_fshin", "v_ffoot"]
DROPS = {"track": (), "no_hp": ("rootz", "rooty"), "no_hp_v": ("rootz", "rooty", "v_rootz", "v_rooty")}
EPISODES, LENGTH = 4, 1000

for seed in map(int, sys.argv[1:]):
    pre = pretrained("cheetah", seed)
    key = jax.random.PRNGKey(500_000 + seed)
    demo = float(pre.data.demo_return)
    t0 = time.time()
    r = np.asarray(compiled(pre.bc_models).evaluate(key, pre.policy, pre.physics_params, EPISODES, LENGTH))
    print(json.dumps(dict(seed=seed, variant="bc", relative=float(r.mean() / demo), returns=r.round(1).tolist(),
                          wall_s=round(time.time() - t0, 1))), flush=True)
    off = pre.policy._replace(cost=pre.policy.cost._replace(alpha_logit=jnp.float32(-30.0)))
    for name, drop in DROPS.items():
        mask = tuple(0.0 if n in drop else float(v) for n, v in zip(NAMES, pre.models.mask))
        models = pre.models._replace(mask=mask)
        t0 = time.time()
        r = np.asarray(compiled(models).evaluate(key, off, pre.physics_params, EPISODES, LENGTH))
        print(json.dumps(dict(seed=seed, variant=name, dropped=list(drop), relative=float(r.mean() / demo),
                              returns=r.round(1).tolist(), wall_s=round(time.time() - t0, 1))), flush=True)
