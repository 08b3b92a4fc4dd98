"""Flow cost whose demonstrator transition is f_D(x, pi_BC(x)) (pre-trained dynamics, BC action)."""
import sys, json, dataclasses, time, jax, jax.numpy as jnp, numpy as np
from ganmpc_jax.runs import load_state
from ganmpc_jax.train import policy_of, compiled, init_state
from ganmpc_jax.agent import make_models
from ganmpc_jax import mpc
from ganmpc_jax.models.cost import CostConfig, make_cost, bind_cost_params
resolved, models, hp, ph, data, step, state = load_state(sys.argv[1])
pol = policy_of(state, hp); env = models.env; demo = float(data.demo_return); cfg = models.config
st0 = jax.jit(lambda k: init_state(k, models, hp, data))(jax.random.PRNGKey(resolved.get("seed", 100)))
dyn_D = st0.dyn
def flow_fn(x, u, p):
    dyn_I, dyn_D, bc, sd = p
    want = models.dynamics.apply(dyn_D, x, models.policy.apply(bc, x))
    return (models.dynamics.apply(dyn_I, x, u) - want) / sd, want
def make_eval(H, aw, ref_guess):
    cost = make_cost(CostConfig(3, 1, H, cfg.cost_hidden, cfg.activation, out_init_scale=0.01, stage="flow"), flow_fn=flow_fn)
    def plan(p, dyn_I, obs):
        def bc_step(x, _):
            u = models.policy.apply(p.bc, x); return models.dynamics.apply(dyn_I, x, u), u
        _, us = jax.lax.scan(bc_step, obs, None, length=H)
        cp = bind_cost_params(p.cost, obs, p.obs_stats, gamma=1.0, action_weight=aw,
                              action_ref=us if ref_guess else None,
                              flow=jax.lax.stop_gradient((dyn_I, dyn_D, p.bc, p.ns.stats.delta.std)))
        return mpc.ilqr(cost.cost, models.dynamics.dynamics, obs, us, cp, dyn_I, num_iterations=10, u_min=-jnp.ones(1), u_max=jnp.ones(1))
    def evaluate(key, p, dyn_I, phys):
        def episode(k):
            def stp(s, _):
                a = plan(p, dyn_I, s.obs).us[0]
                n = env.step(s, a, physics=phys); return n, n.reward
            return jax.lax.scan(stp, env.reset(k, physics=phys), None, length=1000)[1].sum()
        return jax.vmap(episode)(jax.random.split(key, 8))
    return jax.jit(evaluate)
for item in sys.argv[2:]:
    ch = json.loads(item)
    ev = make_eval(ch.get("H", 10), ch.get("aw", 0.01), ch.get("guess", False))
    which = ch.get("dyn", "run")
    d = pol.dyn if which == "run" else dyn_D
    phys = ph if "pm" not in ch else __import__("ganmpc_jax.envs", fromlist=["x"]).physics_params("pendulum", pole_mass=ch["pm"])
    t0 = time.time(); r = np.asarray(ev(jax.random.PRNGKey(500_100), pol, d, phys))
    print(item, "rel %.3f +- %.3f  %.0fs" % (r.mean() / demo, r.std() / demo / np.sqrt(8), time.time() - t0), flush=True)
