import sys, time, jax, jax.numpy as jnp
from ganmpc_jax import config as cfg_lib, demos as demos_lib, envs
from ganmpc_jax.agent import make_models, env_rollouts, make_planner
from ganmpc_jax.train import compiled, demo_data, policy_of
tv = float(sys.argv[1])
config, hparams = cfg_lib.resolve("pendulum", "gan-mpc", "paper", {"terminal_value": tv})
physics = envs.physics_params("pendulum", pole_mass=3.0)
data = demo_data(demos_lib.load("pendulum", None), config)
models = make_models(config)
fns = compiled(models)
t = time.time(); state = fns.init(jax.random.PRNGKey(100), hparams, data); jax.block_until_ready(state)
print("init", round(time.time() - t, 1), flush=True)
policy = policy_of(state, hparams)
plan = jax.jit(jax.vmap(make_planner(models), in_axes=(None, 0)))
obs = data.obs.reshape(-1, data.obs.shape[-1])[::997][:32] if hasattr(data, "obs") else None
print("obs", obs.shape)
t = time.time(); r = plan(policy, obs); jax.block_until_ready(r); print("plan compile+run", round(time.time() - t, 1))
t = time.time()
for _ in range(5): r = plan(policy, obs)
jax.block_until_ready(r); print("plan x5", round(time.time() - t, 2))
print({k: (v.shape, v.dtype) for k, v in r._asdict().items()} if hasattr(r, "_asdict") else type(r))
for k in ("iterations", "num_iterations", "iters", "retries"):
    if hasattr(r, k): print(k, jnp.mean(getattr(r, k)), jnp.max(getattr(r, k)))
roll = jax.jit(lambda p, k: env_rollouts(models, p, physics, k, 4, 100))
t = time.time(); out = roll(policy, jax.random.PRNGKey(5)); jax.block_until_ready(out); print("roll compile+run", round(time.time() - t, 1))
t = time.time(); out = roll(policy, jax.random.PRNGKey(6)); jax.block_until_ready(out); print("roll run", round(time.time() - t, 1))
