import sys, json
import jax, jax.numpy as jnp, numpy as np
from ganmpc_jax import config as cfg_lib, demos as demos_lib, envs
from ganmpc_jax.agent import make_models, make_planner
from ganmpc_jax.train import compiled, demo_data, policy_of
ov = json.loads(sys.argv[1]); pm = float(sys.argv[2])
config, hparams = cfg_lib.resolve("pendulum", "gan-mpc", "paper", ov)
data = demo_data(demos_lib.load("pendulum"), config)
models = make_models(config)
state = compiled(models).init(jax.random.PRNGKey(100), hparams, data)
policy = policy_of(state, hparams)
env = models.env; plan = make_planner(models)
ph = envs.physics_params("pendulum", pole_mass=pm)
@jax.jit
def ep(k):
    s = env.reset(k, physics=ph)
    def step(s, _):
        r = plan(policy, s.obs)
        a = r.us[0]
        bc = models.policy.apply(policy.bc, s.obs)
        n = env.step(s, a, physics=ph)
        return n, (s.obs, a, bc, n.reward)
    return jax.lax.scan(step, s, None, length=1000)[1]
for e in range(2):
    o, a, bc, r = [np.asarray(v) for v in ep(jax.random.PRNGKey(500_100 + e))]
    print("episode", e, "return", r.sum())
    for i in range(0, 1000, 40):
        print(i, np.round(o[i], 2), "a %.2f bc %.2f  rew(next40) %.1f" % (a[i, 0], bc[i, 0], r[i:i+40].sum()))
