import sys, jax, jax.numpy as jnp, numpy as np
from ganmpc_jax.runs import load_state
from ganmpc_jax.train import policy_of
from ganmpc_jax import envs
resolved, models, hp, ph, data, step, state = load_state(sys.argv[1])
pol = policy_of(state, hp)
env = models.env
pm = resolved["physics"].get("pole_mass", 1.0)
keys = jax.random.split(jax.random.PRNGKey(3), 64)
s = jax.vmap(lambda k: env.reset(k, physics=ph))(keys)
def true_next(s, u): return env.step(s, jnp.array([u]), physics=ph).obs
up = jax.vmap(lambda s: true_next(s, 0.5))(s).__array__(); dn = jax.vmap(lambda s: true_next(s, -0.5))(s).__array__()
obs = np.asarray(s.obs)
lu = np.asarray(jax.vmap(lambda x: models.dynamics.apply(pol.dyn, x, jnp.array([0.5])))(s.obs))
ld = np.asarray(jax.vmap(lambda x: models.dynamics.apply(pol.dyn, x, jnp.array([-0.5])))(s.obs))
print("pole_mass", pm, "true dv/du", np.mean(up[:, 2] - dn[:, 2]), "learned", np.mean(lu[:, 2] - ld[:, 2]), "(checkpoint", step, ")")
# demonstrator: learned model at init: from a pretrain-only state
