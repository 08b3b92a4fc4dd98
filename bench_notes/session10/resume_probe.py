# Session 10's probe of the resumed run's recompile (a record, not a tool; run from the repo root with
# .venv/bin/python, one process on core 0, 2026-12-16, jax 0.10.2 CPU). It trains the tests' tiny
# CLI run once into /tmp/s10/tiny, then lowers and compiles the training step with a fresh init's
# state and with the checkpoint's restored state.
# - Before 277e71c (checkpoint.restore returning orbax's committed arrays), an earlier version of
#   these lines gave "relower+compile restored 71.65" and, after it, "fresh-init 0.004". The restored
#   leaves were committed and the fresh ones were not (the 'committed' line below).
# - With 277e71c this version gave "fresh-init 100.3" (the first compile in this process) and then
#   "restored (uncommitted now) 0.0085".
import sys, time, pathlib, shutil
sys.path.insert(0, "/work/main/tests")
import conftest  # the suite's cache folder and XLA flags
import jax
from ganmpc_jax import cli, checkpoint, config as cfg_lib, demos as demos_lib, envs
from ganmpc_jax.agent import make_models
from ganmpc_jax.runs import abstract_state, read_config, settings_of
from ganmpc_jax.train import compiled, demo_data
from test_cli import TINY_FLAGS
out = pathlib.Path("/tmp/s10/tiny")
demo = conftest.record_test_demos(pathlib.Path("/tmp/s10/tinydemo") / "pendulum.npz") if not pathlib.Path("/tmp/s10/tinydemo/pendulum.npz").exists() else pathlib.Path("/tmp/s10/tinydemo/pendulum.npz")
t = time.time()
if not out.exists(): assert cli.main(["train", "--task", "pendulum", "--pole-mass", "2", "--preset", "smoke", "--seed", "3", "--demos", str(demo),
                 "--out", str(out), *TINY_FLAGS, "--no-eval"]) == 0
print("first run", time.time() - t)
resolved = read_config(out)
config, hparams, physics = settings_of(resolved)
models = make_models(config)
data = demo_data(demos_lib.load("pendulum", str(demo)), config)
fns = compiled(models)
s0 = fns.init(jax.random.PRNGKey(3), hparams, data)
_, s1 = checkpoint.restore(out / "checkpoints", abstract_state(models, hparams, data), 1)
a0 = jax.tree.leaves(s0); a1 = jax.tree.leaves(s1)
diff = [(i, (x.dtype, x.shape, getattr(x, "weak_type", None), x.sharding), (y.dtype, y.shape, getattr(y, "weak_type", None), y.sharding)) for i, (x, y) in enumerate(zip(a0, a1))
        if (x.dtype, x.shape, x.weak_type, str(x.sharding)) != (y.dtype, y.shape, y.weak_type, str(y.sharding))]
print("leaves", len(a0), "differ", len(diff)); print(diff[:5])
print("committed", {x._committed for x in a0}, {y._committed for y in a1})
print(repr(a0[0].sharding), repr(a1[0].sharding), a0[0].sharding == a1[0].sharding, hash(a0[0].sharding) == hash(a1[0].sharding))
print(type(a0[0]), type(a1[0]), a0[0].format if hasattr(a0[0], "format") else None, a1[0].format if hasattr(a1[0], "format") else None)
pp = envs.physics_params("pendulum", **physics)
t = time.time(); fns.step.lower(s0, hparams, pp, data).compile(); print("lower+compile fresh-init", time.time() - t)
t = time.time(); fns.step.lower(s1, hparams, pp, data).compile(); print("lower+compile restored (uncommitted now)", time.time() - t)
pp = envs.physics_params("pendulum", **physics)
t = time.time(); fns.step.lower(s0, hparams, pp, data).compile(); print("relower+compile fresh-init", time.time() - t)
