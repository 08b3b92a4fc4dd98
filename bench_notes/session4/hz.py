import sys, json, dataclasses, time, jax, jax.numpy as jnp, numpy as np
from ganmpc_jax.runs import load_state
from ganmpc_jax.train import policy_of, compiled
from ganmpc_jax.agent import make_models
resolved, models, hp, ph, data, step, state = load_state(sys.argv[1])
pol = policy_of(state, hp)
demo = float(data.demo_return)
for item in sys.argv[2:]:
    ch = json.loads(item)
    pw = ch.pop("action_weight", None)
    m = make_models(dataclasses.replace(models.config, **ch))
    p = pol if pw is None else pol._replace(action_weight=jnp.float32(pw))
    t0 = time.time()
    r = np.asarray(compiled(m).evaluate(jax.random.PRNGKey(500_100), p, ph, 8, 1000))
    print(item, "rel %.3f +- %.3f" % (r.mean() / demo, r.std() / demo / np.sqrt(8)), "%.0fs" % (time.time() - t0), flush=True)
