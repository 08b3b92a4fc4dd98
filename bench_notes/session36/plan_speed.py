"""Does the cheetah MPC see forward motion? (issue 11, session 36)

For a trained run folder: ``--episodes`` new episodes of 1000 steps in the imitator's real (MJX) env
with the run's policy (keys ``2_000_000 + seed``, as ``flip_share.py``), then at every 50th step
from 100 to 900 of each, from the real state x_t (H = the run's horizon, 10):

- real: the forward speed (rootx velocity, observation 8) at t and at t + H;
- model: the learned dynamics rolled H steps from x_t under the actions the policy actually took;
- plan: the MPC's own plan from x_t (a fresh solve from the BC guess), its planned speed at H;
- target: N_Psi's H-step path from x_t (what ``stage_cost="track"`` asks the plan to reach), or with
  ``track_target="nearest_demo"`` the run's own targets (the demonstration path after the nearest state);
- BC: the BC plan's (the initial guess's) predicted speed at H.

And the demonstrations' forward speed (mean over all steps) for scale. Means over the sampled
states, in m/s.

    python bench_notes/session36/plan_speed.py --episodes 4 RUN_DIR
"""

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax import agent, demos, runs, train

p = argparse.ArgumentParser()
p.add_argument("run")
p.add_argument("--episodes", type=int, default=4)
args = p.parse_args()
t0 = time.time()
ref = demos.load("cheetah")
resolved, models, hparams, physics, _, step, state = runs.load_state(args.run)
seed = int(resolved["seed"])
H = models.config.horizon
policy = train.policy_of(state, hparams)
rollouts = jax.jit(agent.env_rollouts, static_argnums=(0, 4, 5))
obs, actions, rewards = rollouts(models, policy, physics, jax.random.PRNGKey(2_000_000 + seed), args.episodes, 1000)
obs, actions = np.asarray(obs), np.asarray(actions)
plan = agent.make_planner(models)
V = 8  # rootx velocity in the observation (qpos[1:] then qvel)


@jax.jit
def probe(x, us):
    def model_step(s, u):
        s = models.dynamics.apply(policy.dyn, s, u)
        return s, s[V]

    _, model = jax.lax.scan(model_step, x, us)

    def bc_step(s, _):
        u = models.policy.apply(policy.bc, s)
        s = models.dynamics.apply(policy.dyn, s, u)
        return s, s[V]

    _, bc = jax.lax.scan(bc_step, x, None, length=H)
    target = agent.track_goals(models, policy, x)[:, V]  # the run's own targets (session 38: track_target)
    planned = plan(policy, x).xs[:, V]
    return model[-1], planned[-1], target[-1], bc[-1]


ts = np.arange(100, 901, 50)
rows = []
for e in range(args.episodes):
    for t in ts:
        m, pl, tg, bc = (float(v) for v in probe(jnp.asarray(obs[e, t]), jnp.asarray(actions[e, t:t + H])))
        rows.append((obs[e, t, V], obs[e, t + H, V], m, pl, tg, bc))
r = np.array(rows)
out = dict(run=args.run, seed=seed, checkpoint=step, states=len(r),
           relative=np.round(np.asarray(rewards).sum(axis=1) / float(ref.rewards.sum(axis=1).mean()), 3).tolist(),
           demonstrations_speed=round(float(np.asarray(ref.obs)[:, :, V].mean()), 2),
           real_speed_t=round(float(r[:, 0].mean()), 2), real_speed_t_plus_H=round(float(r[:, 1].mean()), 2),
           model_speed_t_plus_H_taken_actions=round(float(r[:, 2].mean()), 2),
           model_abs_error_t_plus_H=round(float(np.abs(r[:, 2] - r[:, 1]).mean()), 2),
           plan_speed_H=round(float(r[:, 3].mean()), 2), target_speed_H=round(float(r[:, 4].mean()), 2),
           bc_plan_speed_H=round(float(r[:, 5].mean()), 2), wall_s=round(time.time() - t0))
print(json.dumps(out), flush=True)
