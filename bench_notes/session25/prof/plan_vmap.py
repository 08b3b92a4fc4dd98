"""Time the MPC planner on the cheetah: track vs flow, one parameter set vs three vmapped."""
import sys, time
import jax, jax.numpy as jnp
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[3] / "bin"))
from diagnose import pretrained
from ganmpc_jax.agent import make_planner

B = int(sys.argv[1]) if len(sys.argv) > 1 else 16
for stage in ("track", "flow"):
    pre = pretrained("cheetah", 100, overrides={"stage_cost": stage})
    models, policy = pre.models, pre.policy
    plan = make_planner(models)
    x0 = pre.data.obs[:B, 0]
    if x0 is None:
        x0 = jnp.zeros((B, models.config.obs_dim))
    one = jax.jit(jax.vmap(lambda p, x: plan(p, x), in_axes=(None, 0)))
    pol3 = jax.tree.map(lambda a: jnp.stack([a] * 3), policy)
    three = jax.jit(jax.vmap(jax.vmap(lambda p, x: plan(p, x), in_axes=(None, 0)), in_axes=(0, None)))
    for name, fn, args in (("one", one, (policy, x0)), ("three", three, (pol3, x0))):
        t0 = time.time(); jax.block_until_ready(fn(*args)); c = time.time() - t0
        t0 = time.time()
        for _ in range(3):
            jax.block_until_ready(fn(*args))
        print(stage, name, f"B={B} compile+first {c:.1f}s  per call {(time.time()-t0)/3:.3f}s", flush=True)
