"""Cheetah: how strongly must the `track` MPC be held to its BC plan to keep what BC gets?

    python bench_notes/session26/anchor_probe.py SEED [SEED ...]
    python bench_notes/session26/anchor_probe.py --torso-mass 2 --weights 0.3,300 --bc SEED [SEED ...]

Per training seed, at initialisation (as `dist_probe.py`: bin/diagnose.py's `pretrained`, learned
term's weight ~0, 4 x 1000 steps on the tuning keys `500_000 + seed`), the `track` MPC with the
action penalty `w |u - u_BC|^2` (the BC plan as reference, the cheetah's default `action_ref=guess`)
at w = 30 and 300 (the default is 0.3; along BC episodes the stage distance is ~10^3, the torso's
height and pitch at 20-39 demonstrator stds). Prints one JSON line per seed and weight.
"""

import argparse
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
p = argparse.ArgumentParser()
p.add_argument("seeds", type=int, nargs="+")
p.add_argument("--torso-mass", type=float, default=1.0, help="the imitator's torso multiplier")
p.add_argument("--weights", default="30,300")
p.add_argument("--bc", action="store_true", help="BC alone on the same keys as well")
args = p.parse_args()
physics = {} if args.torso_mass == 1.0 else {"torso_mass": args.torso_mass}
for seed in args.seeds:
    pre = pretrained("cheetah", seed, physics)
    key = jax.random.PRNGKey(500_000 + seed)
    demo = float(pre.data.demo_return)
    off = pre.policy._replace(cost=pre.policy.cost._replace(alpha_logit=jnp.float32(-30.0)))
    if args.bc:
        r = np.asarray(compiled(pre.bc_models).evaluate(key, pre.policy, pre.physics_params, EPISODES, LENGTH))
        print(json.dumps(dict(seed=seed, physics=physics, variant="bc", relative=float(r.mean() / demo),
                              returns=r.round(1).tolist())), flush=True)
    for w in map(float, args.weights.split(",")):
        t0 = time.time()
        pol = off._replace(action_weight=jnp.float32(w))
        r = np.asarray(compiled(pre.models).evaluate(key, pol, pre.physics_params, EPISODES, LENGTH))
        print(json.dumps(dict(seed=seed, physics=physics, variant=f"track_aw{w:g}", action_weight=w, relative=float(r.mean() / demo),
                              returns=r.round(1).tolist(), wall_s=round(time.time() - t0, 1))), flush=True)
