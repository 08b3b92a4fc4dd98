"""The shipped cheetah demonstrator run in dm_control's cheetah-run with a heavier torso, two readings.

- ours: torso ``body_mass`` and ``body_inertia`` x M, then ``mj_setConst`` (``ganmpc_jax.envs``);
- theirs: torso ``body_mass`` x int(M), no ``mj_setConst`` (the authors' code, per
  ``../shared/notes/authors-implementation.md``): cheetah-run's reward reads the speed sensor, which
  divides the torso subtree's momentum by the demonstrator's total mass.

Real dm_control episodes (1000 steps, the task's own reward and random initial states), the policy
acting as when it recorded the demonstrations (each action held ``action_repeat`` control steps).
Relative reward = mean return / the demonstrations' mean return (803.8). Also reported for theirs:
the same episodes' return re-read with the true speed of the body they simulate (the subtree's
momentum over its true mass), so the reading's share is apart from the body's.

    python bench_notes/session36/authors_torso_expert.py --episodes 5
"""

import argparse
import time

import jax
import mujoco
import numpy as np
from dm_control import suite
from dm_control.utils import rewards

from ganmpc_jax import demos, experts

p = argparse.ArgumentParser()
p.add_argument("--episodes", type=int, default=5)
p.add_argument("--seed", type=int, default=200)
args = p.parse_args()
expert = experts.load(experts.shipped_path("cheetah"))
policy = jax.jit(expert.policy())
repeat = int(expert.config["action_repeat"])
denominator = float(demos.load("cheetah").rewards.sum(axis=1).mean())


def reward(speed):
    return rewards.tolerance(speed, bounds=(10.0, float("inf")), margin=10.0, value_at_margin=0, sigmoid="linear")


def run(m: float, reading: str):
    returns, true_returns = [], []
    for e in range(args.episodes):
        env = suite.load("cheetah", "run", task_kwargs={"random": args.seed + e})
        ph = env.physics
        if reading == "ours":
            ph.named.model.body_mass["torso"] *= m
            ph.named.model.body_inertia["torso"] *= m
            mujoco.mj_setConst(ph.model.ptr, ph.data.ptr)
        else:
            ph.named.model.body_mass["torso"] *= int(m)
        ts = env.reset()
        total, true_total = 0.0, 0.0
        while not ts.last():
            obs = np.concatenate([ts.observation["position"], ts.observation["velocity"]])
            a = np.asarray(policy(obs))
            for _ in range(repeat):
                ts = env.step(a)
                total += ts.reward
                if reading == "theirs":
                    # true speed of the simulated body: the torso subtree's momentum over its true mass
                    mass = ph.model.body_mass[1:].sum()
                    true_total += float(reward(ph.speed() * ph.model.body_subtreemass[1] / mass))
                if ts.last():
                    break
        returns.append(total)
        true_returns.append(true_total)
    return np.array(returns), np.array(true_returns)


print(f"demonstrations' mean return {denominator:.1f}; {args.episodes} episodes a body, seeds {args.seed}-")
for m in (1.0, 1.5, 2.0):
    for reading in ("ours", "theirs"):
        t0 = time.time()
        ret, true_ret = run(m, reading)
        line = (f"M{m:g} {reading}: relative {ret.mean() / denominator:.3f} +- {ret.std() / denominator:.3f}"
                f" (returns {np.round(np.sort(ret), 1).tolist()})")
        if reading == "theirs":
            line += f"; read with the true speed {true_ret.mean() / denominator:.3f}"
        print(line + f" in {time.time() - t0:.0f}s", flush=True)
