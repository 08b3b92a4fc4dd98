"""N_Psi's targets on the demonstrator's own states (issue 11, session 36; see plan_speed.py).

For a trained run folder: from the demonstrations' states (every 50th step from 100 to 450 of all
50 episodes: the first 500 steps are the training windows), N_Psi's H-step path (the targets of
``stage_cost="track"``) against the demonstration's real state H steps on: the forward speed
(observation 8) at H, its mean absolute error, and the same for the whole observation (RMS over
its 17 entries, in the demonstrations' per-entry std units).

    python bench_notes/session36/target_speed.py RUN_DIR
"""

import argparse
import json

import jax
import numpy as np

from ganmpc_jax import demos, runs, train

p = argparse.ArgumentParser()
p.add_argument("run")
args = p.parse_args()
resolved, models, hparams, _, _, step, state = runs.load_state(args.run)
policy = train.policy_of(state, hparams)
H = models.config.horizon
obs = np.asarray(demos.load("cheetah").obs)
ts = np.arange(100, 451, 50)
x = obs[:, ts].reshape(-1, obs.shape[-1])
real = obs[:, ts + H].reshape(-1, obs.shape[-1])
target = np.asarray(jax.jit(jax.vmap(lambda s: models.next_state.predict_horizon(policy.ns, s, H)[-1]))(x))
std = obs.reshape(-1, obs.shape[-1]).std(axis=0)
print(json.dumps(dict(run=args.run, checkpoint=step, states=len(x), real_speed_t=round(float(x[:, 8].mean()), 2),
                      real_speed_t_plus_H=round(float(real[:, 8].mean()), 2),
                      target_speed_H=round(float(target[:, 8].mean()), 2),
                      target_speed_abs_error=round(float(np.abs(target[:, 8] - real[:, 8]).mean()), 2),
                      target_rms_error_in_std=round(float(np.sqrt((((target - real) / std) ** 2).mean())), 3))))
