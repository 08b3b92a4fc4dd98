"""The paper's evaluation protocol and the relative reward, in one place.

Protocol (Section 5): ``episodes`` rollouts (paper: 50) of ``length`` steps (1000) of the trained
policy in the imitator's real env, from the task's random initial states; the score is the relative
reward ``R_imitator / R_demonstrator`` (Eq. 3), the denominator being the demonstrator's mean return
over the same length. Evaluation keys are kept apart from training keys: a run trained with seed
``s`` is evaluated with ``PRNGKey(EVAL_SEED_OFFSET + s)``, and tuning uses other seeds again
(``bin/diagnose.py``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["EVAL_SEED_OFFSET", "eval_seed", "relative_reward", "record"]

EVAL_SEED_OFFSET = 1_000_000


def eval_seed(train_seed: int) -> int:
    """The evaluation seed of a run trained with ``train_seed`` (disjoint from training seeds)."""
    return EVAL_SEED_OFFSET + int(train_seed)


def relative_reward(returns, demonstrator_return: float) -> tuple[float | None, float | None]:
    """``(mean, std)`` of ``returns / demonstrator_return``; ``(None, None)`` if the denominator is
    not positive (the ratio is undefined for a demonstrator that earned nothing)."""
    returns = np.asarray(returns, np.float64)
    demo = float(demonstrator_return)
    if not demo > 0:
        return None, None
    return float(returns.mean() / demo), float(returns.std() / demo)


def record(returns, demonstrator_return: float, *, seed: int, length: int, wall_s: float) -> dict:
    """The ``eval.json`` record of one evaluation: returns, their mean/std, the relative reward."""
    returns = np.asarray(returns, np.float64).ravel()
    rel, rel_std = relative_reward(returns, demonstrator_return)
    return dict(mean=float(returns.mean()), std=float(returns.std()), episodes=int(returns.size), length=int(length),
                returns=returns.tolist(), demonstrator_return=float(demonstrator_return), relative_reward=rel,
                relative_std=rel_std, seed=int(seed), wall_s=float(wall_s))
