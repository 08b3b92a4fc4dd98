"""gen_windows=fixed keeps the numbers: a tiny pendulum run (gan-mpc and l2-mpc-sa, 3 generator steps) with
the code before f1e88c5 and after it, metrics and the first cost leaves written to a JSON each:

    PYTHONPATH=<snapshot of f8f9507> python same_numbers.py old.json
    PYTHONPATH=<snapshot of f1e88c5> python same_numbers.py new.json

Session 40: the two files equal (every metric of both algorithms, bit for bit)."""
import sys, json, jax, numpy as np
from ganmpc_jax import config as config_lib, demos, envs
from ganmpc_jax.agent import make_models
from ganmpc_jax.train import demo_data, train
TINY = dict(num_demos=4, traj_len=20, n_pre=1, n_dyn=1, n_mpc=2, horizon=3, gen_len=3, batch_size=4,
            dyn_hidden=(16, 16), cost_hidden=(16, 16), policy_hidden=(16,), next_state_hidden=(16,),
            disc_hidden=8, ilqr_iterations=2, bc_epochs=1, ns_epochs=1, eval_episodes=2, eval_len=10, gen_steps=3)
out = {}
for algo in ("gan-mpc", "l2-mpc-sa"):
    cfg, hp = config_lib.resolve("pendulum", algo, "smoke", TINY)
    data = demo_data(demos.load("pendulum"), cfg)
    ph = envs.physics_params("pendulum", pole_mass=2.0)
    state, m = jax.jit(lambda k: train(k, make_models(cfg), hp, ph, data))(jax.random.PRNGKey(0))
    out[algo] = {k: np.asarray(v).tolist() for k, v in m.items()} | {"cost": [np.asarray(x).ravel()[:5].tolist() for x in jax.tree.leaves(state.cost)]}
json.dump(out, open(sys.argv[1], "w"))
