"""Session 49: does the demonstrator-occupancy value (``terminal_value``, pendulum's default since
session 14, never tried on the cheetah) tell a trained cheetah imitator's states from the
demonstrator's? Offline, from one trained run's checkpoint: its demonstrations and its replay set
(the imitator's real-env states of every training iteration).

Prints one JSON line each:
  * the distance, in the demonstrator's normalised coordinates, from a state to the nearest of 2048
    reference demonstration states (10th / 50th / 90th percentiles), demonstrator and imitator states;
  * per kernel bandwidth: the density ``rho`` (``ganmpc_jax.models.value``'s kernel, scaled by the
    demonstrator states' maximum) at both sets of states; the regression targets (the discounted
    occupancy-to-go) at steps 0, 10, ..., 499 of the demonstrations, averaged over demonstrations;
  * per bandwidth: the value MLP regressed on those targets as ``train.init_state`` does (Adam 1e-3,
    batches of 128, 4000 steps here), evaluated at both sets: how it extrapolates to the imitator's
    states, where it is never fitted.

    PYTHONPATH=/tmp/snaps/s49 python bench_notes/session49/value_probe.py RUN_DIR
"""

import json
import sys

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ganmpc_jax.models.value import ValueConfig, make_value
from ganmpc_jax.normalize import normalize
from ganmpc_jax.runs import load_state


def main(run):
    _, _, _, _, data, _, state = load_state(run, None)
    obs = jnp.asarray(data.obs)
    n = obs.shape[-1]
    st = state.obs_stats
    z = normalize(st, obs.reshape(-1, n))
    episodes = int(state.buffer_count)
    imit_raw = jnp.asarray(state.buffer_obs)[:episodes].reshape(-1, n)
    imit = normalize(st, imit_raw)
    key = jax.random.PRNGKey(0)
    refs = z[jax.random.choice(key, z.shape[0], (2048,), replace=False)]
    rng = np.random.default_rng(0)
    zd = z[rng.choice(z.shape[0], 3000, replace=False)]
    zi = imit[rng.choice(imit.shape[0], min(3000, imit.shape[0]), replace=False)]

    def rho(q, bw):
        out = [jnp.mean(jnp.exp(-jnp.sum((q[i:i + 512, None] - refs[None]) ** 2, -1) / (2 * bw ** 2)), 1)
               for i in range(0, q.shape[0], 512)]
        return np.asarray(jnp.concatenate(out))

    def nearest(q):
        return np.asarray(jnp.sqrt(jnp.min(jnp.sum((q[:, None] - refs[None]) ** 2, -1), 1)))

    pct = lambda x: np.percentile(x, [10, 50, 90]).round(4).tolist()  # noqa: E731
    print(json.dumps(dict(run=run, imitator_states=int(imit.shape[0]), nearest_ref_demo=pct(nearest(zd[:1000])),
                          nearest_ref_imitator=pct(nearest(zi[:1000])))), flush=True)
    states = obs.reshape(-1, n)
    for bw in (0.3, 1.0, 2.0, 3.0):
        rd, ri = rho(zd, bw), rho(zi, bw)
        top = max(float(rd.max()), 1e-30)
        vm = make_value(ValueConfig(n, bandwidth=bw))
        g = np.asarray(vm.targets(key, obs, st))
        line = dict(bandwidth=bw, rho_demo=pct(rd / top), rho_imitator=pct(ri / top),
                    togo_at_step={t: round(float(g[:, t].mean()), 3) for t in (0, 10, 25, 50, 100, 250, 499)})
        if bw >= 1.0:
            tg = jnp.asarray(g).reshape(-1)
            p = vm.init(jax.random.PRNGKey(1), st)
            opt = optax.adam(1e-3)
            os_ = opt.init(p)

            @jax.jit
            def update(p, os_, k):
                i = jax.random.randint(k, (128,), 0, states.shape[0])
                loss, grad = jax.value_and_grad(
                    lambda p: jnp.mean((jax.vmap(vm.apply, (None, 0))(p, states[i]) - tg[i]) ** 2))(p)
                u, os_ = opt.update(grad, os_)
                return optax.apply_updates(p, u), os_, loss

            for t in range(4000):
                p, os_, loss = update(p, os_, jax.random.PRNGKey(100 + t))
            value = jax.jit(jax.vmap(vm.apply, (None, 0)))
            line.update(fit_loss=round(float(loss), 5), V_demo=pct(np.asarray(value(p, states[::7]))),
                        V_imitator=pct(np.asarray(value(p, imit_raw[::3]))))
        print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
