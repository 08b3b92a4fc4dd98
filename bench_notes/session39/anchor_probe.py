"""What does the anchor to the BC plan do at the broken front ankle? (issue 11, session 39)

Session 38's plan-speed probe found the broken-front-ankle MPC planning slower than its own BC
guess and following neither target path; the plan's other parts (the action penalty
``action_weight |u - u_BC|^2``, 0.3 at this body, and the learned model) were not separated.
This re-evaluates one trained run (training seeds only) with the anchor's weight changed at
evaluation alone (a traced hyperparameter: one compile), everything learned as trained, on the
same new episodes for every weight (keys ``4_000_000 + seed``), so the differences are paired.

    python bench_notes/session39/anchor_probe.py --episodes 4 --weights 0,0.03,0.3,3,300 RUN_DIR

Prints one JSON line: per weight, the episodes' relative rewards and their mean.
"""

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax import agent, demos, runs, train

p = argparse.ArgumentParser()
p.add_argument("run")
p.add_argument("--episodes", type=int, default=4)
p.add_argument("--weights", default="0,0.03,0.3,3,300")
args = p.parse_args()
t0 = time.time()
ref_return = float(np.asarray(demos.load("cheetah").rewards).sum(axis=1).mean())
resolved, models, hparams, physics, _, step, state = runs.load_state(args.run)
seed = int(resolved["seed"])
policy = train.policy_of(state, hparams)
rollouts = jax.jit(agent.env_rollouts, static_argnums=(0, 4, 5))
key = jax.random.PRNGKey(4_000_000 + seed)
out = dict(run=args.run, seed=seed, checkpoint=step, trained_action_weight=float(hparams.action_weight),
           episodes=args.episodes, key=4_000_000 + seed, by_weight={})
for w in (float(x) for x in args.weights.split(",")):
    _, _, rewards = rollouts(models, policy._replace(action_weight=jnp.float32(w)), physics, key, args.episodes, 1000)
    rel = np.asarray(rewards).sum(axis=1) / ref_return
    out["by_weight"][str(w)] = dict(relative=np.round(rel, 3).tolist(), mean=round(float(rel.mean()), 4))
    print(f"[{time.time() - t0:7.0f}s] weight {w}: {out['by_weight'][str(w)]}", flush=True)
out["wall_s"] = round(time.time() - t0)
print(json.dumps(out), flush=True)
