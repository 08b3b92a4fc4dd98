"""GAN-MPC's losses, the Polyak update and the optimiser, as pure functions.

Notation: ``N`` samples, ``B`` trajectories of ``P`` states; ``n`` observation
size, ``m`` action size. Every loss returns ``(loss, metrics)`` with ``loss`` a
``()`` array and ``metrics`` a flat dict of ``()`` arrays, so it can be used as
``jax.grad(loss_fn, has_aux=True)``. Model-based losses take the model's
NamedTuple of functions (from ``ganmpc_jax.models.make_*``) as their third
argument: close over it (``functools.partial``) before ``jit``.

Supervised losses (Algorithm 1, initialisation and step 2):
  * :func:`dynamics_loss` -- MSE of the predicted change of state in normalised
    delta space, ``((x' - x - mean_dx) / std_dx - net(z, u))^2`` averaged over
    samples and features. The paper writes ``(s' - T(s, a))^2`` in raw units;
    normalising weighs features of different units alike (and is the authors'
    choice too).
  * :func:`bc_loss` -- MSE between the BC policy's and the demonstrator's actions.
  * :func:`next_state_loss` -- as the dynamics loss, for ``N_Psi``.
  All three take optional per-sample ``weights`` (a replay buffer's validity mask).

Adversarial losses (Algorithm 1, steps 4 and 5), on the discriminator's logits
``l`` with ``Q = sigmoid(l)``:
  * :func:`discriminator_loss` -- ``-E_real log Q - E_fake log(1 - Q)`` (the
    paper's objective, maximised there, minimised here) plus the R1 penalty
    ``gamma_r1 / 2 * E_real ||grad_x l(x)||^2`` (Mescheder et al., 2018), the
    gradient taken with respect to the raw states the discriminator is given and
    of the logit (not of ``Q``), as in R1's definition.
  * :func:`generator_loss` -- the paper's ``E_fake log(1 - Q)`` (minimised by the
    generator), or with ``non_saturating=True`` the usual ``-E_fake log Q``, which
    has the same fixed point and stronger gradients while ``Q`` is small.

L2 baselines (Xiao et al., 2022): :func:`l2_mpc_sa_loss` (states and actions) and
:func:`l2_mpc_s_loss` (states only): squared Euclidean distance per time step,
summed over features, averaged over trajectories and time; states compared in
normalised coordinates when statistics are given, with an optional state mask.

Optimisation: :func:`polyak` and :func:`make_optimizer`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import optax

from ganmpc_jax.normalize import NormStats, denormalize, normalize

__all__ = [
    "DiscriminatorBatch",
    "StateActions",
    "StatePairs",
    "Trajectories",
    "Transitions",
    "bc_loss",
    "discriminator_loss",
    "dynamics_loss",
    "generator_loss",
    "l2_mpc_s_loss",
    "l2_mpc_sa_loss",
    "logistic_loss",
    "make_optimizer",
    "next_state_loss",
    "polyak",
    "r1_penalty",
    "set_hyperparams",
]

Metrics = dict[str, jax.Array]


class Transitions(NamedTuple):
    """State transitions for the dynamics loss.

    Attributes:
      obs: ``(N, n)`` states ``s``.
      action: ``(N, m)`` actions ``a``.
      next_obs: ``(N, n)`` the states ``s'`` that followed.
    """

    obs: jax.Array
    action: jax.Array
    next_obs: jax.Array


class StateActions(NamedTuple):
    """Demonstrator (state, action) pairs for behaviour cloning.

    Attributes:
      obs: ``(N, n)``.
      action: ``(N, m)``.
    """

    obs: jax.Array
    action: jax.Array


class StatePairs(NamedTuple):
    """Demonstrator (state, next state) pairs for ``N_Psi``.

    Attributes:
      obs: ``(N, n)``.
      next_obs: ``(N, n)``.
    """

    obs: jax.Array
    next_obs: jax.Array


class DiscriminatorBatch(NamedTuple):
    """State trajectories for the discriminator.

    Attributes:
      real: ``(B_real, P, n)`` demonstrator windows.
      fake: ``(B_fake, P, n)`` generator rollouts.
    """

    real: jax.Array
    fake: jax.Array


class Trajectories(NamedTuple):
    """State-action trajectories for the L2 baselines.

    Attributes:
      states: ``(B, P, n)``.
      actions: ``(B, P - 1, m)`` (or any ``(B, P', m)`` matching the other side).
    """

    states: jax.Array
    actions: jax.Array


def _weighted_mean(per_sample: jax.Array, weights: jax.Array | None) -> jax.Array:
    """Mean of ``(N,)`` values, weighted by ``(N,)`` weights when given."""
    if weights is None:
        return jnp.mean(per_sample)
    weights = jnp.asarray(weights, per_sample.dtype)
    if weights.shape != per_sample.shape:
        raise ValueError(f"weights must have shape {per_sample.shape}, got {weights.shape}")
    return jnp.sum(weights * per_sample) / jnp.maximum(jnp.sum(weights), jnp.finfo(per_sample.dtype).tiny)


# --------------------------------------------------------------------------- supervised


def dynamics_loss(
    params: Any,
    batch: Transitions,
    model: Any,
    weights: jax.Array | None = None,
) -> tuple[jax.Array, Metrics]:
    """MSE of the dynamics model in normalised delta space.

    Args:
      params: ``DynamicsParams``.
      batch: ``Transitions`` with ``(N, .)`` arrays.
      model: the ``DynamicsModel`` from ``make_dynamics``.
      weights: optional ``(N,)`` per-transition weights.

    Returns:
      ``(loss, metrics)``; ``loss = mean_{i,j} (target_ij - pred_ij)^2`` with
      ``target = (s' - s - mean_dx) / std_dx``; metrics ``dynamics_loss`` and
      ``dynamics_raw_mse`` (MSE of the next state in raw units). An ensemble
      (``model.config.ensemble > 1``) is fitted member by member: the loss is the mean of
      the members' losses (each member's gradient is its own loss's, over ``E``), and
      ``dynamics_raw_mse`` is the ensemble's mean prediction's.
    """
    delta_stats = jax.lax.stop_gradient(params.stats.delta)
    target = normalize(delta_stats, batch.next_obs - batch.obs)
    if model.config.ensemble > 1:
        members = model.member_deltas(params, batch.obs, batch.action)
        per_member = jax.vmap(lambda p: _weighted_mean(jnp.mean((p - target) ** 2, axis=-1), weights))(members)
        loss = jnp.mean(per_member)
        pred = jnp.mean(members, axis=0)
    else:
        pred = model.normalized_delta(params, batch.obs, batch.action)
        loss = _weighted_mean(jnp.mean((pred - target) ** 2, axis=-1), weights)
    raw_pred = batch.obs + pred * delta_stats.std + delta_stats.mean
    raw = _weighted_mean(jnp.mean((raw_pred - batch.next_obs) ** 2, axis=-1), weights)
    return loss, {"dynamics_loss": loss, "dynamics_raw_mse": jax.lax.stop_gradient(raw)}


def bc_loss(
    params: Any,
    batch: StateActions,
    model: Any,
    weights: jax.Array | None = None,
) -> tuple[jax.Array, Metrics]:
    """MSE between the BC policy's actions and the demonstrator's.

    Args:
      params: ``PolicyParams``.
      batch: ``StateActions`` with ``(N, .)`` arrays.
      model: the ``PolicyModel`` from ``make_policy``.
      weights: optional ``(N,)`` per-sample weights.

    Returns:
      ``(loss, {"bc_loss": loss})`` with ``loss = mean_{i,j} (a_ij - pi(s_i)_j)^2``.
    """
    pred = model.apply(params, batch.obs)
    loss = _weighted_mean(jnp.mean((pred - batch.action) ** 2, axis=-1), weights)
    return loss, {"bc_loss": loss}


def next_state_loss(
    params: Any,
    batch: StatePairs,
    model: Any,
    weights: jax.Array | None = None,
) -> tuple[jax.Array, Metrics]:
    """MSE of ``N_Psi`` in normalised delta space (see :func:`dynamics_loss`).

    Args:
      params: ``NextStateParams``.
      batch: ``StatePairs`` with ``(N, n)`` arrays.
      model: the ``NextStateModel`` from ``make_next_state``.
      weights: optional ``(N,)`` per-sample weights.

    Returns:
      ``(loss, metrics)`` with metrics ``next_state_loss`` and ``next_state_raw_mse``.
    """
    delta_stats = jax.lax.stop_gradient(params.stats.delta)
    pred = model.normalized_delta(params, batch.obs)
    target = normalize(delta_stats, batch.next_obs - batch.obs)
    loss = _weighted_mean(jnp.mean((pred - target) ** 2, axis=-1), weights)
    raw_pred = batch.obs + pred * delta_stats.std + delta_stats.mean
    raw = _weighted_mean(jnp.mean((raw_pred - batch.next_obs) ** 2, axis=-1), weights)
    return loss, {"next_state_loss": loss, "next_state_raw_mse": jax.lax.stop_gradient(raw)}


# --------------------------------------------------------------------------- adversarial


def logistic_loss(real_logits: jax.Array, fake_logits: jax.Array) -> jax.Array:
    """The discriminator's cross-entropy on logits.

    ``mean(softplus(-real)) + mean(softplus(fake))``
    ``= -E_real log sigmoid(l) - E_fake log(1 - sigmoid(l))``, computed stably.

    Args:
      real_logits: ``(B_real,)`` logits of demonstrator trajectories.
      fake_logits: ``(B_fake,)`` logits of generator trajectories.

    Returns:
      ``()`` loss.
    """
    return jnp.mean(jax.nn.softplus(-real_logits)) + jnp.mean(jax.nn.softplus(fake_logits))


def r1_penalty(logit_fn: Callable[[jax.Array], jax.Array], real: jax.Array) -> jax.Array:
    """``E_real ||grad_x l(x)||^2``, the R1 penalty without its ``gamma / 2``.

    Args:
      logit_fn: maps ``(B, ...)`` samples to ``(B,)`` logits, each logit a function
        of its own sample only (true of the discriminator: no batch statistics).
      real: ``(B, ...)`` real samples.

    Returns:
      ``()`` mean over the batch of the squared norm of each sample's input gradient.
    """
    grads = jax.grad(lambda x: jnp.sum(logit_fn(x)))(real)
    per_sample = jnp.sum(grads.reshape(grads.shape[0], -1) ** 2, axis=-1)
    return jnp.mean(per_sample)


def discriminator_loss(
    params: Any,
    batch: DiscriminatorBatch,
    model: Any,
    gamma_r1: float | jax.Array = 1.0,
) -> tuple[jax.Array, Metrics]:
    """Logistic loss plus the R1 penalty on real samples.

    ``loss = logistic_loss(l(real), l(fake)) + gamma_r1 / 2 * r1_penalty(l, real)``.

    Args:
      params: ``DiscriminatorParams`` (or any parameters ``model.apply`` accepts).
      batch: ``DiscriminatorBatch`` of ``(B, P, n)`` real and fake trajectories.
      model: anything with ``apply(params, states (B, P, n)) -> (B,)`` logits, e.g.
        the ``DiscriminatorModel`` from ``make_discriminator``.
      gamma_r1: R1 weight ``gamma`` (the paper gives no value); may be traced.

    Returns:
      ``(loss, metrics)``; metrics ``disc_loss``, ``disc_logistic``, ``disc_r1``
      (the unweighted penalty), ``disc_real_prob`` and ``disc_fake_prob`` (mean
      ``Q``), ``disc_accuracy`` (fraction classified right at ``Q = 0.5``).
    """
    logit_fn = lambda x: model.apply(params, x)  # noqa: E731
    real_logits = logit_fn(batch.real)
    fake_logits = logit_fn(batch.fake)
    logistic = logistic_loss(real_logits, fake_logits)
    stats = getattr(params, "stats", None)
    if isinstance(stats, NormStats):
        # R1 in the discriminator's own normalised coordinates: in raw units a feature the
        # demonstrations barely vary (std near its floor) would scale the penalty by 1/std^2 and
        # swamp the logistic loss.
        stats = jax.lax.stop_gradient(stats)
        r1 = r1_penalty(lambda z: logit_fn(denormalize(stats, z)), normalize(stats, batch.real))
    else:
        r1 = r1_penalty(logit_fn, batch.real)
    loss = logistic + 0.5 * gamma_r1 * r1
    correct = jnp.concatenate([real_logits > 0, fake_logits < 0]).astype(real_logits.dtype)
    metrics = {
        "disc_loss": loss,
        "disc_logistic": logistic,
        "disc_r1": r1,
        "disc_real_prob": jnp.mean(jax.nn.sigmoid(real_logits)),
        "disc_fake_prob": jnp.mean(jax.nn.sigmoid(fake_logits)),
        "disc_accuracy": jnp.mean(correct),
    }
    return loss, jax.tree.map(jax.lax.stop_gradient, metrics)


def generator_loss(
    params: Any,
    fake: jax.Array,
    model: Any,
    non_saturating: bool = False,
) -> tuple[jax.Array, Metrics]:
    """The generator's loss on its trajectories, given the discriminator.

    Differentiate it with respect to ``fake`` (and chain into the MPC solution's
    gradient with respect to the cost parameters); ``params`` are the
    discriminator's, held fixed.

    Args:
      params: ``DiscriminatorParams``.
      fake: ``(B, P, n)`` generator state trajectories.
      model: anything with ``apply(params, states) -> (B,)`` logits.
      non_saturating: static; ``False`` gives the paper's ``E log(1 - Q)``
        ``= -mean(softplus(l))``, ``True`` gives ``-E log Q = mean(softplus(-l))``.

    Returns:
      ``(loss, {"gen_loss": loss, "gen_fake_prob": mean Q(fake)})``.
    """
    logits = model.apply(params, fake)
    if non_saturating:
        loss = jnp.mean(jax.nn.softplus(-logits))
    else:
        loss = -jnp.mean(jax.nn.softplus(logits))
    return loss, {"gen_loss": loss, "gen_fake_prob": jax.lax.stop_gradient(jnp.mean(jax.nn.sigmoid(logits)))}


# --------------------------------------------------------------------------- L2 baselines


def _state_distance(
    states: jax.Array,
    demo_states: jax.Array,
    stats: NormStats | None,
    mask: jax.Array | None,
) -> jax.Array:
    if states.shape != demo_states.shape:
        raise ValueError(f"states {states.shape} and demo_states {demo_states.shape} must have the same shape")
    diff = states - demo_states
    if stats is not None:
        diff = diff / jax.lax.stop_gradient(stats.std)
    if mask is not None:
        diff = diff * mask
    return jnp.mean(jnp.sum(diff**2, axis=-1))


def l2_mpc_s_loss(
    states: jax.Array,
    demo_states: jax.Array,
    *,
    stats: NormStats | None = None,
    mask: jax.Array | None = None,
) -> tuple[jax.Array, Metrics]:
    """L2-MPC-S: squared distance of state trajectories.

    Args:
      states: ``(B, P, n)`` generated states.
      demo_states: ``(B, P, n)`` demonstrator states, aligned in time.
      stats: optional statistics; differences are divided by ``stats.std``.
      mask: optional ``(n,)`` 0/1 mask of compared variables.

    Returns:
      ``(loss, {"l2_state": loss})`` with
      ``loss = mean_{b,t} sum_j (mask_j (s - s^D)_btj / std_j)^2``.
    """
    loss = _state_distance(states, demo_states, stats, mask)
    return loss, {"l2_state": loss}


def l2_mpc_sa_loss(
    generated: Trajectories,
    demo: Trajectories,
    *,
    stats: NormStats | None = None,
    mask: jax.Array | None = None,
    action_weight: float | jax.Array = 1.0,
) -> tuple[jax.Array, Metrics]:
    """L2-MPC-SA: squared distance of state and action trajectories.

    Args:
      generated: ``Trajectories`` of ``(B, P, n)`` states and ``(B, P', m)`` actions.
      demo: the demonstrator's, of the same shapes, aligned in time.
      stats: optional state statistics (see :func:`l2_mpc_s_loss`).
      mask: optional ``(n,)`` state mask.
      action_weight: weight of the action term (actions are already in ``[-1, 1]``).

    Returns:
      ``(loss, metrics)``; ``loss = l2_state + action_weight * l2_action`` with
      ``l2_action = mean_{b,t} ||a - a^D||^2``.
    """
    state = _state_distance(generated.states, demo.states, stats, mask)
    if generated.actions.shape != demo.actions.shape:
        raise ValueError(
            f"generated actions {generated.actions.shape} and demo actions {demo.actions.shape} "
            "must have the same shape"
        )
    action = jnp.mean(jnp.sum((generated.actions - demo.actions) ** 2, axis=-1))
    loss = state + action_weight * action
    return loss, {"l2_loss": loss, "l2_state": state, "l2_action": action}


# --------------------------------------------------------------------------- optimisation


def polyak(old: Any, new: Any, tau: float | jax.Array) -> Any:
    """Polyak mixing of two parameter pytrees: ``tau * old + (1 - tau) * new``.

    ``tau`` is the weight kept on the OLD parameters: the authors' factor 0.9 keeps
    90 % of the previous generator and moves 10 % of the way to the freshly
    optimised one ("updated slowly", Algorithm 1 step 5). Note this is the
    opposite convention to brax/SAC's target-network ``tau`` (weight on the new).

    Args:
      old: the parameters before the update.
      new: the parameters after the optimiser step; same structure as ``old``.
      tau: ``()`` weight of ``old``, in ``[0, 1]``; may be traced.

    Returns:
      A pytree like ``old``, each leaf in its original dtype.
    """
    return jax.tree.map(lambda o, n: (tau * o + (1.0 - tau) * n).astype(jnp.result_type(o)), old, new)


def _clipped_adam(learning_rate: jax.Array, max_norm: jax.Array) -> optax.GradientTransformation:
    return optax.chain(optax.clip_by_global_norm(max_norm), optax.adam(learning_rate))


def make_optimizer(lr: float | jax.Array, clip: float | jax.Array = 1.0) -> optax.GradientTransformation:
    """Adam with global gradient-norm clipping, both hyperparameters traceable.

    The paper uses "global weight clipping in the Adam optimizer"; we read it as
    clipping the global norm of the gradient before Adam (Keras' ``Adam(
    global_clipnorm=...)``, which the authors' TF-era wording matches), i.e.
    ``optax.chain(clip_by_global_norm(clip), adam(lr))``. The paper gives no clip
    value; 1.0 is the default here.

    ``lr`` and ``clip`` live in the optimiser state (``optax.inject_hyperparams``),
    so they may be traced arrays: build the optimiser inside the function you
    ``vmap`` over learning rates, and one compiled step serves every value. Read
    them back as ``opt_state.hyperparams["learning_rate"]`` / ``["max_norm"]``.

    Args:
      lr: Adam learning rate (paper: 1e-5), a float or ``()`` array.
      clip: maximum global norm of the gradient, a float or ``()`` array.

    Returns:
      An ``optax.GradientTransformation``.
    """
    return optax.inject_hyperparams(_clipped_adam)(learning_rate=lr, max_norm=clip)


def set_hyperparams(opt_state: Any, lr: float | jax.Array, clip: float | jax.Array) -> Any:
    """The state of a :func:`make_optimizer` optimiser with its learning rate and clip replaced.

    ``optax.inject_hyperparams`` reads the rate from the optimiser STATE, not from the
    transformation, so a step that rebuilds the optimiser from new hyperparameters would silently
    keep the old rate; :func:`ganmpc_jax.train.train_step` calls this first, so the
    :class:`~ganmpc_jax.config.HParams` given to each step are the ones used.

    Args:
      opt_state: the state from ``make_optimizer(...).init``.
      lr: the learning rate, a float or ``()`` array.
      clip: the maximum global gradient norm.

    Returns:
      The state, with dtypes kept (so it can be a ``lax.scan`` carry).
    """
    hp = dict(opt_state.hyperparams)
    hp["learning_rate"] = jnp.asarray(lr, jnp.result_type(hp["learning_rate"]))
    hp["max_norm"] = jnp.asarray(clip, jnp.result_type(hp["max_norm"]))
    return opt_state._replace(hyperparams=hp)
