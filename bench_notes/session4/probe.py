import jax, jax.numpy as jnp, numpy as np
from ganmpc_jax import config as cfg_lib, demos as demos_lib, envs
from ganmpc_jax.agent import make_models, make_planner
from ganmpc_jax.train import compiled, demo_data, policy_of
import sys, json
ov = json.loads(sys.argv[1])
config, hparams = cfg_lib.resolve("pendulum", "gan-mpc", "paper", ov)
demos = demos_lib.load("pendulum")
data = demo_data(demos, config)
models = make_models(config)
state = compiled(models).init(jax.random.PRNGKey(100), hparams, data)
policy = policy_of(state, hparams)
#, getattr(demos, "_fields", None) or dir(demos)[:5])
obs = np.asarray(demos.obs)[:5, :500].reshape(-1, 3); act = np.asarray(demos.actions)[:5, :500].reshape(-1, 1)
nxt = np.asarray(demos.obs)[:5, 1:501].reshape(-1, 3)
grid = jnp.linspace(-1, 1, 201)[:, None]
sd = policy.ns.stats.delta.std
print("delta std", sd, "obs std", policy.obs_stats.std)
def best(x):
    want = models.next_state.apply(policy.ns, x)
    pred = jax.vmap(lambda u: models.dynamics.apply(policy.dyn, x, u))(grid)
    c = jnp.sum(((pred - want) / sd) ** 2, -1)
    return grid[jnp.argmin(c), 0], (want - x) / sd
b, _ = jax.vmap(best)(jnp.asarray(obs))
ns_err = (np.asarray(jax.vmap(lambda x: models.next_state.apply(policy.ns, x))(jnp.asarray(obs))) - nxt) / np.asarray(sd)
dy_err = (np.asarray(jax.vmap(lambda x, u: models.dynamics.apply(policy.dyn, x, u))(jnp.asarray(obs), jnp.asarray(act))) - nxt) / np.asarray(sd)
bc = np.asarray(jax.vmap(lambda x: models.policy.apply(policy.bc, x))(jnp.asarray(obs)))[:, 0]
print("ns err rms per dim (delta-std units)", np.sqrt((ns_err**2).mean(0)), "dyn err", np.sqrt((dy_err**2).mean(0)))
print("flow argmin vs demo action: rms", np.sqrt(((np.asarray(b) - act[:, 0])**2).mean()), " bc vs demo", np.sqrt(((bc - act[:, 0])**2).mean()))
plan = jax.jit(jax.vmap(lambda x: make_planner(models)(policy, x).us[0]))
u0 = np.asarray(plan(jnp.asarray(obs[::10])))[:, 0]
print("mpc first action vs demo rms", np.sqrt(((u0 - act[::10, 0])**2).mean()))
print("sign errors", int(((u0 * act[::10, 0]) < -0.01).sum()), "of", len(u0), "mean|u0|/mean|a|", np.abs(u0).mean() / np.abs(act[::10,0]).mean())
for i in range(0, 0):
    print(i, np.round(obs[i], 3), "demo a %.3f bc %.3f flow %.3f mpc %.3f" % (act[i, 0], bc[i], b[i], u0[i // 10]))
