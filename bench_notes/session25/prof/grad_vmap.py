"""Time the generator-like gradient through the MPC planner on the cheetah: track vs flow,
one parameter set vs three vmapped (B states each)."""
import sys, time
import jax, jax.numpy as jnp
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[3] / "bin"))
from diagnose import pretrained
from ganmpc_jax.agent import make_planner

B = int(sys.argv[1]) if len(sys.argv) > 1 else 16
for stage in sys.argv[2].split(",") if len(sys.argv) > 2 else ("track", "flow"):
    pre = pretrained("cheetah", 100, overrides={"stage_cost": stage})
    policy = pre.policy
    plan = make_planner(pre.models)
    x0 = pre.data.obs[:B, 0]

    def loss(cost, pol, xs):
        res = jax.vmap(lambda x: plan(pol._replace(cost=cost), x))(xs)
        return jnp.sum(res.xs ** 2)

    g_one = jax.jit(jax.grad(loss))
    g_three = jax.jit(jax.vmap(jax.grad(loss), in_axes=(0, 0, None)))
    pol3 = jax.tree.map(lambda a: jnp.stack([a] * 3), policy)
    for name, fn, args in (("one", g_one, (policy.cost, policy, x0)), ("three", g_three, (pol3.cost, pol3, x0))):
        t0 = time.time(); jax.block_until_ready(fn(*args)); c = time.time() - t0
        t0 = time.time()
        for _ in range(2):
            jax.block_until_ready(fn(*args))
        print(stage, name, f"B={B} compile+first {c:.1f}s  grad per call {(time.time()-t0)/2:.3f}s", flush=True)
