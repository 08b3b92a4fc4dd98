"""Does the MPC lose at P3 because its learned model never saw the imitator near the top?
Fine-tune the trained run's dynamics on imitator transitions from the gain-3 BC probe (which visits the
top), then evaluate the MPC (same cost) with the original and the fine-tuned dynamics."""
import sys, json, dataclasses, time, jax, jax.numpy as jnp, numpy as np, optax
from ganmpc_jax.runs import load_state
from ganmpc_jax.train import policy_of, compiled
from ganmpc_jax.agent import make_models
from ganmpc_jax import losses
resolved, models, hp, ph, data, step, state = load_state(sys.argv[1])
pol = policy_of(state, hp); env = models.env; demo = float(data.demo_return)
def probe_eps(key, n, length, gain):
    def episode(k):
        def st(s, _):
            a = jnp.clip(gain * models.policy.apply(pol.bc, s.obs), -1, 1)
            # some exploration noise so that the model sees varied actions
            nxt = env.step(s, a, physics=ph)
            return nxt, (s.obs, a, nxt.obs)
        return jax.lax.scan(st, env.reset(k, physics=ph), None, length=length)[1]
    return jax.vmap(episode)(jax.random.split(key, n))
o, a, o2 = jax.jit(probe_eps, static_argnums=(1, 2, 3))(jax.random.PRNGKey(7), 10, 500, 3.0)  # 5000 transitions: the paper's budget
noise = 0.3 * jax.random.normal(jax.random.PRNGKey(8), a.shape)
tr = losses.Transitions(o.reshape(-1, 3), jnp.clip(a + 0 * noise, -1, 1).reshape(-1, 1), o2.reshape(-1, 3))
opt = optax.adam(1e-3); dyn = pol.dyn; os_ = opt.init(dyn)
@jax.jit
def fit(dyn, os_, key):
    def body(c, k):
        d, s = c
        i = jax.random.randint(k, (128,), 0, tr.obs.shape[0])
        b = losses.Transitions(tr.obs[i], tr.action[i], tr.next_obs[i])
        (l, _), g = jax.value_and_grad(lambda p: losses.dynamics_loss(p, b, models.dynamics), has_aux=True)(d)
        u, s = opt.update(g, s, d)
        return (optax.apply_updates(d, u), s), l
    (d, s), ls = jax.lax.scan(body, (dyn, os_), jax.random.split(key, 2000))
    return d, s, ls
dyn2, _, ls = fit(dyn, os_, jax.random.PRNGKey(9))
print("fine-tune loss first/last", float(ls[0]), float(ls[-1]), flush=True)
for item in sys.argv[2:]:
    ch = json.loads(item); pw = ch.pop("action_weight", None)
    m = make_models(dataclasses.replace(models.config, **ch))
    for name, d in (("run's dynamics", pol.dyn), ("fine-tuned on top-covering data", dyn2)):
        p = pol._replace(dyn=d) if pw is None else pol._replace(dyn=d, action_weight=jnp.float32(pw))
        r = np.asarray(compiled(m).evaluate(jax.random.PRNGKey(500_100), p, ph, 8, 1000))
        print(item, name, "rel %.3f +- %.3f" % (r.mean() / demo, r.std() / demo / np.sqrt(8)), flush=True)
