"""Session 33: the shipped cheetah demonstrator (brax SAC) run in the imitators' bodies.

Is a broken-ankle row hard for the body or only for BC? The demonstrator's own policy, acting as
when it recorded the demonstrations, in each body at torso x1: relative reward = mean return over
``--episodes`` episodes of 1000 steps / the demonstrations' mean return (803.8).

    python bench_notes/session33/expert_in_bodies.py --episodes 10
"""

import argparse
import time

import numpy as np

from ganmpc_jax import demos, envs, experts, recording

p = argparse.ArgumentParser()
p.add_argument("--episodes", type=int, default=10)
p.add_argument("--seed", type=int, default=100)
args = p.parse_args()
expert = experts.load(experts.shipped_path("cheetah"))
ref = demos.load("cheetah")
denominator = float(ref.rewards.sum(axis=1).mean())
print(f"demonstrations' mean return {denominator:.1f}")
for ankle in (None, "front", "back", "front_limp", "back_limp"):
    t = time.time()
    env = envs.make("cheetah", broken_ankle=ankle)
    out = recording.record(env, expert.policy(), num_episodes=args.episodes, seed=args.seed,
                           action_repeat=expert.config["action_repeat"])
    ret = np.asarray(out["rewards"]).sum(axis=1)
    print(f"broken_ankle={ankle}: relative {ret.mean() / denominator:.3f} +- {ret.std() / denominator:.3f} "
          f"(returns {np.round(np.sort(ret), 1).tolist()}) in {time.time() - t:.0f}s", flush=True)
