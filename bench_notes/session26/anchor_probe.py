"""Cheetah: how strongly must the `track` MPC be held to its BC plan to keep what BC gets?

    python bench_notes/session26/anchor_probe.py SEED [SEED ...]

Per training seed, at initialisation (as `dist_probe.py`: bin/diagnose.py's `pretrained`, learned
term's weight ~0, 4 x 1000 steps on the tuning keys `500_000 + seed`), the `track` MPC with the
action penalty `w |u - u_BC|^2` (the BC plan as reference, the cheetah's default `action_ref=guess`)
at w = 30 and 300 (the default is 0.3; along BC episodes the stage distance is ~10^3, the torso's
height and pitch at 20-39 demonstrator stds). Prints one JSON line per seed and weight.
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

EPISODES, LENGTH = 4, 1000
for seed in map(int, sys.argv[1:]):
    pre = pretrained("cheetah", seed)
    key = jax.random.PRNGKey(500_000 + seed)
    demo = float(pre.data.demo_return)
    off = pre.policy._replace(cost=pre.policy.cost._replace(alpha_logit=jnp.float32(-30.0)))
    for w in (30.0, 300.0):
        t0 = time.time()
        pol = off._replace(action_weight=jnp.float32(w))
        r = np.asarray(compiled(pre.models).evaluate(key, pol, pre.physics_params, EPISODES, LENGTH))
        print(json.dumps(dict(seed=seed, variant=f"track_aw{w:g}", action_weight=w, relative=float(r.mean() / demo),
                              returns=r.round(1).tolist(), wall_s=round(time.time() - t0, 1))), flush=True)
