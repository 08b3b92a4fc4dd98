"""Where does a trained pendulum run's plan end, with and without its learned terminal term?

For the same states as ``bin/diagnose.py --learned-effect`` (half the demonstrator's, half the
imitator's own replay set, key 0), plans with the trained cost and with the learned term removed
(``models.without_learned_term``), and prints per state set the mean of the plan's last planned
height (observation 0, cos of the pole angle: 1 upright, -1 hanging), the share of plans ending
upright (height > 0.9), and the mean planned action.

    python bench_notes/session23/plan_height.py RUN_DIR [RUN_DIR ...]
"""

import json
import sys

import jax
import numpy as np

from ganmpc_jax.agent import make_planner
from ganmpc_jax.models import without_learned_term
from ganmpc_jax.runs import load_state
from ganmpc_jax.train import _demo_windows, _replay_states, policy_of

for run_dir in sys.argv[1:]:
    _, models, hparams, _, data, step, state = load_state(run_dir, None)
    policy = policy_of(state, hparams)
    k_win, k_buf = jax.random.split(jax.random.PRNGKey(0))
    sets = {"demonstrator_states": _demo_windows(k_win, data, 64, 1)[0][:, 0],
            "imitator_states": _replay_states(k_buf, state.buffer_obs, int(state.buffer_count), 64)}
    plan = jax.jit(jax.vmap(make_planner(models), in_axes=(None, 0)))
    ablated = policy._replace(cost=without_learned_term(policy.cost))
    out = {"run": run_dir}
    for name, starts in sets.items():
        row = {"start_height": float(np.mean(starts[:, 0]))}
        for tag, pol in (("trained", policy), ("without_learned", ablated)):
            p = plan(pol, starts)
            end = np.asarray(p.xs[:, -1, 0])
            row[tag] = dict(end_height=float(end.mean()), ends_upright=float((end > 0.9).mean()),
                            mean_action=float(np.asarray(p.us).mean()),
                            mean_abs_action=float(np.abs(np.asarray(p.us)).mean()))
        out[name] = row
    print(json.dumps(out), flush=True)
