"""Equations in the training step's program, with and without the terminal value (tracing only)."""
import sys, time, collections, jax
from ganmpc_jax import config as cfg_lib, demos as demos_lib, envs
from ganmpc_jax.agent import make_models
from ganmpc_jax.train import compiled, demo_data, train_step

def count(jaxpr, acc):
    for e in jaxpr.eqns:
        acc[e.primitive.name] += 1
        for p in e.params.values():
            subs = p if isinstance(p, (list, tuple)) else [p]
            for s in subs:
                if hasattr(s, "jaxpr") and hasattr(s.jaxpr, "eqns"): count(s.jaxpr, acc)
                elif hasattr(s, "eqns"): count(s, acc)
    return acc

physics = envs.physics_params("pendulum", pole_mass=3.0)
for tv in (0.0, 10.0):
    config, hp = cfg_lib.resolve("pendulum", "gan-mpc", sys.argv[1], {"terminal_value": tv})
    data = demo_data(demos_lib.load("pendulum", None), config)
    models = make_models(config)
    state = jax.eval_shape(lambda k: compiled(models).init(k, hp, data), jax.random.PRNGKey(0))
    t = time.time()
    jp = jax.make_jaxpr(lambda s: train_step(s, models, hp, physics, data))(state)
    acc = count(jp.jaxpr, collections.Counter())
    print(f"terminal_value={tv}: {sum(acc.values())} equations (traced in {time.time()-t:.1f}s); "
          f"while {acc['while']}, scan {acc['scan']}, cond {acc['cond']}, dot_general {acc['dot_general']}", flush=True)
