"""Session 49: does the occupancy value (``terminal_value``) change what a trained cheetah run does?

Closed loop, paired by episode: the run's policy as trained, then the same policy with the value's
output layer zeroed (its terminal term ``w (1 - V)`` becomes the constant ``w``, so the plans are
those of the MPC without it), both from key ``500_000 + seed`` (apart from the training and the
held-out evaluation keys). Also, over the first episode's states of each policy, the spread of
``w (1 - V(s))``: how much the term could pull a plan.

    PYTHONPATH=/tmp/snaps/s49 python bench_notes/session49/value_ablation.py RUN_DIR [EPISODES]
"""

import json
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax.runs import load_state
from ganmpc_jax.train import compiled, policy_of


def main(run, episodes=8, length=1000):
    resolved, models, hparams, physics_params, data, step, state = load_state(run, None)
    if models.value is None:
        raise SystemExit(f"{run}: trained without terminal_value; nothing to ablate")
    policy = policy_of(state, hparams)
    seed = int(resolved.get("seed", 0))
    key = jax.random.PRNGKey(500_000 + seed)
    demo_ret = float(data.demo_return)
    zero = lambda path, x: jnp.zeros_like(x) if any(getattr(k, "key", None) == "out" for k in path) else x  # noqa: E731
    flat = policy._replace(value=policy.value._replace(net=jax.tree_util.tree_map_with_path(zero, policy.value.net)))
    evaluate = compiled(models).evaluate
    w = float(models.config.terminal_value)
    value = jax.jit(jax.vmap(models.value.apply, (None, 0)))
    out = dict(run=str(run), checkpoint=step, seed=seed, eval_key=500_000 + seed, episodes=episodes, weight=w,
               bandwidth=float(models.config.value_bandwidth))
    returns = {}
    for name, pol in (("trained", policy), ("value_flat", flat)):
        t0 = time.time()
        returns[name] = np.asarray(evaluate(key, pol, physics_params, episodes, length), np.float64)
        out[name] = dict(relative=round(float(returns[name].mean() / demo_ret), 4),
                         returns=returns[name].round(1).tolist(), wall_s=round(time.time() - t0, 1))
    d = returns["trained"] - returns["value_flat"]
    out["trained_minus_flat"] = dict(relative=round(float(d.mean() / demo_ret), 4),
                                     relative_std=round(float(d.std() / demo_ret), 4),
                                     episodes_higher=int((d > 0).sum()), episodes_lower=int((d < 0).sum()))
    v_buf = np.asarray(value(policy.value, jnp.asarray(state.buffer_obs)[: int(state.buffer_count)].reshape(-1, data.obs.shape[-1])[::5]))
    out["terminal_term_on_imitator_states"] = np.percentile(w * (1 - v_buf), [10, 50, 90]).round(3).tolist()
    print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main(sys.argv[1], *(int(a) for a in sys.argv[2:]))
