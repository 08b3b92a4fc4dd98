"""Do our cheetah imitators end on their backs? (issue 11, session 36)

For each trained run folder (a table cell's ``seed<k>/``), ``--episodes`` new episodes of 1000 steps
in the imitator's real (MJX) env with the run's policy, from keys ``2_000_000 + k`` (neither a
training nor a table evaluation key), and per episode: the return relative to the demonstrations'
mean, the share of steps with the torso pitched past vertical (``cos(rooty) < 0``; rooty is
observation 1), the first step at which it is, and the mean |action| (the six motors' mean; the
demonstrations' is printed first). The demonstrations' own flipped share is 0.

    python bench_notes/session36/flip_share.py --episodes 8 RUN_DIR [RUN_DIR ...]
"""

import argparse
import json
import pathlib
import time

import jax
import numpy as np

from ganmpc_jax import agent, demos, runs, train

p = argparse.ArgumentParser()
p.add_argument("runs", nargs="+")
p.add_argument("--episodes", type=int, default=8)
args = p.parse_args()
ref = demos.load("cheetah")
denominator = float(ref.rewards.sum(axis=1).mean())
print(json.dumps(dict(demonstrations_mean_abs_action=round(float(np.abs(ref.actions).mean()), 3))), flush=True)
for run in args.runs:
    t0 = time.time()
    resolved, models, hparams, physics, _, step, state = runs.load_state(run)
    seed = int(resolved["seed"])
    rollouts = jax.jit(agent.env_rollouts, static_argnums=(0, 4, 5))
    obs, actions, rewards = rollouts(models, train.policy_of(state, hparams), physics,
                               jax.random.PRNGKey(2_000_000 + seed), args.episodes, 1000)
    flipped = np.cos(np.asarray(obs)[:, 1:, 1]) < 0
    rel = np.asarray(rewards).sum(axis=1) / denominator
    first = [int(np.argmax(f)) if f.any() else None for f in flipped]
    print(json.dumps(dict(run=str(pathlib.Path(run)), seed=seed, checkpoint=step, relative=np.round(rel, 3).tolist(),
                          flipped_share=np.round(flipped.mean(axis=1), 2).tolist(), first_flip_step=first,
                          mean_abs_action=np.round(np.abs(np.asarray(actions)).mean(axis=(1, 2)), 3).tolist(),
                          wall_s=round(time.time() - t0))), flush=True)
