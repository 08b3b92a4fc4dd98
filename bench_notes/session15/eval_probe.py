import dataclasses, json, sys, time
import jax, numpy as np
from ganmpc_jax.agent import make_models
from ganmpc_jax.runs import load_state
from ganmpc_jax.train import compiled, policy_of
run = sys.argv[1]; eps = int(sys.argv[2]); length = int(sys.argv[3]); variants = sys.argv[4].split(",")
_, models0, hparams, physics, data, step, state = load_state(run)
policy = policy_of(state, hparams)
for v in variants:
    kw = {}
    for item in v.split("+"):
        if item == "base": continue
        k, val = item.split("=")
        kw[k] = None if val == "none" else (float(val) if k in ("terminal_value", "ilqr_cost_tol") else (int(val) if k == "ilqr_iterations" else val))
    cfg = dataclasses.replace(models0.config, **kw)
    fns = compiled(make_models(cfg))
    states = fns.eval_start(jax.random.PRNGKey(500_000), physics, eps)
    t0 = time.perf_counter(); adv = fns.eval_advance.lower(policy, states, physics, length).compile(); c = time.perf_counter() - t0
    t0 = time.perf_counter(); states, (_, _, r) = jax.block_until_ready(adv(policy, states, physics)); s = time.perf_counter() - t0
    it = float(np.sum(states.mpc.iterations) / np.sum(states.mpc.steps))
    print(json.dumps(dict(variant=v, compile_s=round(c, 1), run_s=round(s, 2), per_step_ms=round(1000 * s / length, 2), iters=round(it, 2), ret=float(np.asarray(r).sum(1).mean()))), flush=True)
