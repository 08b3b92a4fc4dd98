"""The iLQR solves of one trained run from 32 demonstration states (one demonstration, every
1/32 of its length): iterations, convergence, regularisation, gradient norm, cost before and after.

    PYTHONPATH=. python bench_notes/session15/solve_iterations.py RUN_DIR
"""
import sys, time, json
import jax, jax.numpy as jnp, numpy as np
from ganmpc_jax.agent import make_planner
from ganmpc_jax.runs import load_state
from ganmpc_jax.train import policy_of
run = sys.argv[1]
_, models, hparams, physics, data, step, state = load_state(run)
policy = policy_of(state, hparams)
plan = make_planner(models)
obs = np.asarray(data.obs)  # (N, T, n)
idx = np.arange(0, obs.shape[1], obs.shape[1] // 32)[:32]
x0 = jnp.asarray(obs[0, idx])
f = jax.jit(jax.vmap(lambda x: plan(policy, x)))
t0 = time.perf_counter(); res = jax.block_until_ready(f(x0)); print("compile+run", time.perf_counter() - t0)
t0 = time.perf_counter(); res = jax.block_until_ready(f(x0)); print("run", time.perf_counter() - t0)
print("iterations", np.asarray(res.iterations).tolist())
print("converged", np.asarray(res.converged).astype(int).tolist())
print("reg", np.asarray(res.reg).tolist())
print("grad_norm", np.round(np.asarray(res.grad_norm), 6).tolist())
print("cost", np.round(np.asarray(res.cost), 4).tolist())
print("cost_init", np.round(np.asarray(res.cost_init), 4).tolist())
