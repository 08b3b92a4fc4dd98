"""GAN-MPC training (the paper's Algorithm 1) as pure functions of one state pytree.

Notation: ``n`` observation size, ``m`` action size, ``H`` the MPC horizon, ``P`` the generator
rollout length, ``B`` the discriminator batch, ``N`` demonstrations of ``L = traj_len`` steps,
``R = n_mpc * k_rollouts`` imitator rollouts kept in the replay set.

The pieces, each pure and jit-able:

* :func:`init_state` -- Algorithm 1's initialisation: Glorot-uniform networks, the dynamics model
  pre-trained on demonstrator transitions (``n_pre`` epochs), the BC policy and the demonstrator's
  next-state predictor ``N_Psi`` fitted.
* :func:`train_step` -- one iteration: K imitator rollouts in the real MJX env of the imitator's
  physics with the MPC policy, dynamics fine-tuning on the replay set, B/2 generator rollouts of
  length P in the learned model from the first states of B/2 demonstrator windows (or, with
  ``gen_start="replay"``, from states of the imitator's own rollouts), a
  discriminator update (logistic + R1), a generator update through the iLQR solutions (implicit
  gradients), then Polyak mixing. One ``jax.jit`` covers it all.
* :func:`train` -- ``init_state`` then ``lax.scan`` of ``train_step``: a whole run, which can be
  ``jax.vmap``-ped over keys, :class:`~ganmpc_jax.config.HParams` and physics.

The baselines share everything but the generator's loss: ``l2-mpc-s`` / ``l2-mpc-sa`` replace the
discriminator by the squared distance of the generated states (and actions) to the demonstrator's
window; ``bc`` stops after initialisation and acts with the BC policy.

Choices the paper leaves open are written where they are made and collected in BENCHMARKS.md.
"""

from __future__ import annotations

import contextlib
import functools
from typing import Any, Callable, Iterator, NamedTuple

import chex
import jax
import jax.numpy as jnp
import optax
from flax import struct

from ganmpc_jax import losses
from ganmpc_jax.agent import Models, MPCParams, env_rollouts, make_episode_chunks, make_generator
from ganmpc_jax.config import HParams, TrainConfig
from ganmpc_jax.normalize import NormStats, fit_stats, fit_transition_stats, normalize


# ----------------------------------------------------------------------------------- data


@struct.dataclass
class DemoData:
    """Demonstrations as device arrays (a traced argument of :func:`train`).

    Attributes:
      obs: ``(N, L+1, n)``; ``actions``: ``(N, L, m)``.
      demo_return: ``()`` the demonstrator's mean return over the evaluation length, the
        denominator of the relative reward.
    """

    obs: jax.Array
    actions: jax.Array
    demo_return: jax.Array


def demo_data(demos, config: TrainConfig) -> DemoData:
    """Cuts a :class:`ganmpc_jax.demos.Demos` to ``config.num_demos`` x ``config.traj_len``.

    The denominator of the relative reward is the mean return over the first ``eval_len`` steps
    of all the loaded demonstrations (Table A.3 reports returns over 1000 steps).
    """
    if demos.num_demos < config.num_demos:
        raise ValueError(f"num_demos={config.num_demos} but the demonstration file holds {demos.num_demos}")
    if demos.num_steps < config.traj_len:
        raise ValueError(f"traj_len={config.traj_len} but the demonstrations have {demos.num_steps} steps")
    cut = demos.take(config.num_demos, config.traj_len)
    ret = demos.rewards[:, : config.eval_len].sum(axis=1).mean()
    return DemoData(jnp.asarray(cut.obs), jnp.asarray(cut.actions), jnp.asarray(ret, jnp.float32))


# ----------------------------------------------------------------------------- the state


@struct.dataclass
class TrainState:
    """Everything a run carries from one iteration to the next.

    The replay set is a fixed-capacity buffer of ``R`` rollouts (``count`` of them filled), so
    the state keeps one shape through the run. ``dyn_demo`` is the dynamics model as pre-trained
    on the demonstrator's transitions, kept frozen (a model of the demonstrator's body, which
    ``stage_cost="flow"`` reads); ``dyn`` is the imitator's, fine-tuned every iteration.
    """

    key: jax.Array
    iteration: jax.Array
    dyn: Any
    dyn_opt: Any
    dyn_demo: Any
    cost: Any
    cost_opt: Any
    disc: Any
    disc_opt: Any
    bc: Any
    ns: Any
    obs_stats: NormStats
    buffer_obs: jax.Array
    buffer_actions: jax.Array
    buffer_count: jax.Array
    value: Any = None  # the occupancy value (``terminal_value > 0``), fitted at init, then fixed
    demo_paths: Any = None  # the demonstrations' states (``track_target="nearest_demo"``), fixed


def policy_of(state: TrainState, hparams: HParams) -> MPCParams:
    return MPCParams(state.dyn, state.cost, state.bc, state.ns, state.obs_stats,
                  jnp.asarray(hparams.gamma, jnp.float32), jnp.asarray(hparams.action_weight, jnp.float32),
                  state.dyn_demo, state.value, state.demo_paths)


# ------------------------------------------------------------------------- supervised fits


def _fit(loss_fn, params, opt, opt_state, sample, key, num_steps):
    """``num_steps`` Adam steps of ``loss_fn(params, batch)`` on ``sample(key) -> batch``.

    ``num_steps`` may be traced (then a ``fori_loop`` with a dynamic bound: forward only).
    """

    def body(_, carry):
        params, opt_state, key, _ = carry
        key, sub = jax.random.split(key)
        (loss, _), grads = jax.value_and_grad(loss_fn, has_aux=True)(params, sample(sub))
        updates, opt_state = opt.update(grads, opt_state, params)
        return optax.apply_updates(params, updates), opt_state, key, loss

    params, opt_state, _, loss = jax.lax.fori_loop(0, num_steps, body, (params, opt_state, key, jnp.float32(0)))
    return params, opt_state, loss


def _transitions(obs, actions, idx_flat, L):
    """Transitions number ``idx_flat`` of rollouts ``obs (R, L+1, n)``, ``actions (R, L, m)``."""
    r, t = idx_flat // L, idx_flat % L
    return losses.Transitions(obs[r, t], actions[r, t], obs[r, t + 1])


def dynamics_error(model, params, obs, actions, horizon: int):
    """The dynamics model's error on rollouts ``obs (R, L+1, n)``, ``actions (R, L, m)``.

    Returns ``(one_step, open_loop)``: the one-step error in the units of ``dyn_loss`` (normalised
    delta MSE) over every transition, and the open-loop error after ``horizon`` steps (the MPC's
    lookahead): from every ``horizon``-th state, the model rolled ``horizon`` steps with the recorded
    actions, RMS of its last state's gap to the real one in units of the observation std. Both are
    the prediction's, the MPC's model: an ensemble's one-step error is its mean prediction's, not the
    mean of its members' losses that ``dyn_loss`` fits (by Jensen's inequality never larger).
    """
    R, L = actions.shape[:2]
    batch = _transitions(obs, actions, jnp.arange(R * L), L)
    if model.config.ensemble > 1:
        target = normalize(jax.lax.stop_gradient(params.stats.delta), batch.next_obs - batch.obs)
        one_step = jnp.mean((model.normalized_delta(params, batch.obs, batch.action) - target) ** 2)
    else:  # the same number, as dyn_loss computes it
        one_step, _ = losses.dynamics_loss(params, batch, model)
    H = min(horizon, L)
    starts = jnp.arange(0, L - H + 1, H)  # (S,), static length
    steps = starts[:, None] + jnp.arange(H)[None]  # (S, H)

    def step(x, u):
        return model.apply(params, x, u), None

    last, _ = jax.lax.scan(step, obs[:, starts], jnp.moveaxis(actions[:, steps], 2, 0))
    gap = (last - obs[:, starts + H]) / params.stats.obs.std
    return one_step, jnp.sqrt(jnp.mean(gap ** 2))


def _steps_per_epoch(num_samples, batch):
    return (num_samples + batch - 1) // batch


# ------------------------------------------------------------------------------- init


def init_state(key: jax.Array, models: Models, hparams: HParams, data: DemoData) -> TrainState:
    """Algorithm 1's initialisation (pre-training included); pure and jit-able."""
    cfg = models.config
    B = cfg.batch_size
    N, L = data.actions.shape[:2]
    n, m = models.env.observation_size, models.env.action_size
    (k_dyn, k_dyn_fit, k_bc, k_bc_fit, k_ns, k_ns_fit, k_cost, k_disc,
     k_state) = jax.random.split(key, 9)  # named, in this order, so that results stay as they were

    # Normalisation statistics come from the demonstrator's data (the only data at the start).
    obs_flat = data.obs[:, :-1].reshape(-1, n)
    next_flat = data.obs[:, 1:].reshape(-1, n)
    obs_stats = fit_stats(data.obs.reshape(-1, n))
    trans_stats = fit_transition_stats(obs_flat, next_flat)
    demo_count = N * L

    sample_demo = lambda k: jax.random.randint(k, (B,), 0, demo_count)  # noqa: E731

    dyn = models.dynamics.init(k_dyn, trans_stats)
    dyn_optim = losses.make_optimizer(hparams.lr_dyn, hparams.clip)
    dyn_opt = dyn_optim.init(dyn)
    dyn, dyn_opt, _ = _fit(
        lambda p, b: losses.dynamics_loss(p, b, models.dynamics), dyn, dyn_optim, dyn_opt,
        lambda k: _transitions(data.obs, data.actions, sample_demo(k), L), k_dyn_fit,
        cfg.n_pre * _steps_per_epoch(demo_count, B))

    bc = models.policy.init(k_bc, obs_stats)
    bc_optim = losses.make_optimizer(hparams.lr_bc, hparams.clip)
    bc, _, _ = _fit(
        lambda p, b: losses.bc_loss(p, b, models.policy), bc, bc_optim, bc_optim.init(bc),
        lambda k: (lambda i: losses.StateActions(obs_flat[i], data.actions.reshape(-1, m)[i]))(sample_demo(k)),
        k_bc_fit, cfg.bc_epochs * _steps_per_epoch(demo_count, B))

    ns = models.next_state.init(k_ns, trans_stats)
    ns_optim = losses.make_optimizer(hparams.lr_ns, hparams.clip)
    ns, _, _ = _fit(
        lambda p, b: losses.next_state_loss(p, b, models.next_state), ns, ns_optim, ns_optim.init(ns),
        lambda k: (lambda i: losses.StatePairs(obs_flat[i], next_flat[i]))(sample_demo(k)),
        k_ns_fit, cfg.ns_epochs * _steps_per_epoch(demo_count, B))

    value = None
    if models.value is not None:  # its keys are folded from ``key`` so that the others stay as they were
        k_value, k_value_fit, k_value_refs = jax.random.split(jax.random.fold_in(key, 7), 3)
        targets = models.value.targets(k_value_refs, data.obs, obs_stats).reshape(-1)
        states = data.obs.reshape(-1, n)
        value = models.value.init(k_value, obs_stats)
        value_optim = losses.make_optimizer(hparams.lr_ns, hparams.clip)

        def value_loss(p, i):
            pred = jax.vmap(models.value.apply, in_axes=(None, 0))(p, states[i])
            return jnp.mean((pred - targets[i]) ** 2), None

        value, _, _ = _fit(value_loss, value, value_optim, value_optim.init(value),
                           lambda k: jax.random.randint(k, (B,), 0, states.shape[0]), k_value_fit,
                           cfg.ns_epochs * _steps_per_epoch(states.shape[0], B))
    cost = models.cost.init(k_cost)
    disc = models.discriminator.init(k_disc, obs_stats, jnp.asarray(models.mask))
    gan_optim = losses.make_optimizer(hparams.lr, hparams.clip)
    R = cfg.n_mpc * cfg.k_rollouts
    return TrainState(
        key=k_state, iteration=jnp.int32(0), dyn=dyn, dyn_opt=dyn_opt, dyn_demo=dyn,
        cost=cost, cost_opt=gan_optim.init(cost), disc=disc, disc_opt=gan_optim.init(disc),
        bc=bc, ns=ns, obs_stats=obs_stats,
        buffer_obs=jnp.zeros((R, cfg.traj_len + 1, n), jnp.float32),
        buffer_actions=jnp.zeros((R, cfg.traj_len, m), jnp.float32),
        buffer_count=jnp.int32(0), value=value,
        demo_paths=data.obs if cfg.track_target == "nearest_demo" else None)


# ------------------------------------------------------------------------ one iteration


def _demo_windows(key, data: DemoData, num: int, P: int):
    """``num`` random windows of ``P`` states (and ``P-1`` actions) from the demonstrations."""
    N, L = data.actions.shape[:2]
    k1, k2 = jax.random.split(key)
    i = jax.random.randint(k1, (num,), 0, N)
    t = jax.random.randint(k2, (num,), 0, L - P + 2)
    take_obs = jax.vmap(lambda i, t: jax.lax.dynamic_slice_in_dim(data.obs[i], t, P))
    take_act = jax.vmap(lambda i, t: jax.lax.dynamic_slice_in_dim(data.actions[i], t, P - 1))
    return take_obs(i, t), take_act(i, t)


def _replay_states(key, buffer_obs, count, num: int):
    """``num`` states drawn uniformly from the first ``count`` rollouts of the replay set."""
    k1, k2 = jax.random.split(key)
    i = jax.random.randint(k1, (num,), 0, count)
    t = jax.random.randint(k2, (num,), 0, buffer_obs.shape[1])
    return buffer_obs[i, t]


def train_step(state: TrainState, models: Models, hparams: HParams, physics, data: DemoData):
    """One iteration of Algorithm 1. Returns ``(state, metrics)`` (metrics: dict of scalars)."""
    cfg = models.config
    B, P, L, K = cfg.batch_size, cfg.gen_len, cfg.traj_len, cfg.k_rollouts
    key, k_roll, k_dyn, k_win, k_disc = jax.random.split(state.key, 5)
    metrics: dict[str, jax.Array] = {}
    if cfg.algo == "bc":  # behaviour cloning has no training loop: its policy is fixed at init
        return state.replace(key=key, iteration=state.iteration + 1), metrics

    # 1. Imitator rollouts in the real env (imitator physics), appended to the replay set.
    obs, actions, rewards = env_rollouts(models, policy_of(state, hparams), physics, k_roll, K, L)
    at = state.buffer_count
    buffer_obs = jax.lax.dynamic_update_slice_in_dim(state.buffer_obs, obs, at, axis=0)
    buffer_actions = jax.lax.dynamic_update_slice_in_dim(state.buffer_actions, actions, at, axis=0)
    count = at + K
    metrics["rollout_return"] = rewards.sum(axis=1).mean()
    #    The model's error on these rollouts before it is fitted on them: held-out imitator data.
    metrics["dyn_heldout"], metrics["dyn_heldout_h"] = dynamics_error(
        models.dynamics, state.dyn, obs, actions, cfg.horizon)

    # 2. Dynamics fine-tuning: n_dyn epochs over the filled part of the replay set.
    filled = count * L
    dyn_optim = losses.make_optimizer(hparams.lr_dyn, hparams.clip)
    dyn, dyn_opt, dyn_loss = _fit(
        lambda p, b: losses.dynamics_loss(p, b, models.dynamics), state.dyn, dyn_optim,
        losses.set_hyperparams(state.dyn_opt, hparams.lr_dyn, hparams.clip),
        lambda k: _transitions(buffer_obs, buffer_actions, jax.random.randint(k, (B,), 0, filled), L),
        k_dyn, cfg.n_dyn * _steps_per_epoch(filled, B))
    metrics["dyn_loss"] = dyn_loss
    #    The fitted model's error on the same new episodes, now part of its training data: against
    #    dyn_heldout, what the fit learnt of them; against the next iteration's dyn_heldout, how far
    #    that carries to episodes it has not seen.
    metrics["dyn_fitted"], metrics["dyn_fitted_h"] = dynamics_error(models.dynamics, dyn, obs, actions, cfg.horizon)
    state = state.replace(dyn=dyn, dyn_opt=dyn_opt, buffer_obs=buffer_obs,
                          buffer_actions=buffer_actions, buffer_count=count)

    # 3. Generator rollouts from the first states of B/2 demonstrator windows (Algorithm 1), or
    #    from B/2 states the imitator visited in the real env (``gen_start="replay"``).
    #    (The replay draw folds a constant into ``k_win`` so that ``demo`` runs keep their keys.)
    #    ``gen_windows="fresh"`` draws a new batch for each generator step (step 5).
    def draw(k):  # B/2 demonstrator windows (states, actions) and the generator's starts
        real_states, real_actions = _demo_windows(k, data, B // 2, P)
        if cfg.gen_start == "demo":
            return real_states, real_actions, real_states[:, 0]
        return real_states, real_actions, _replay_states(jax.random.fold_in(k, 1), buffer_obs, count, B // 2)

    windows = draw(k_win)
    real_states, _, starts = windows
    generate = jax.vmap(make_generator(models), in_axes=(None, 0))
    policy = policy_of(state, hparams)
    gan_optim = losses.make_optimizer(hparams.lr, hparams.clip)

    def generated(cost_params, starts):
        return generate(policy._replace(cost=cost_params), starts)

    if cfg.algo == "gan-mpc":
        def seen(windows):  # what the discriminator sees of a (B/2, P, n) batch of windows
            return windows - windows[:, :1] if cfg.disc_input == "relative" else windows

        fake_states, _ = generated(state.cost, starts)
        fake_states = jax.lax.stop_gradient(fake_states)
        chex.assert_equal_shape([fake_states, real_states])  # trace-time: (B/2, P, n) both

        # 4. Discriminator update (logistic loss + R1 on the demonstrator's windows).
        batch = losses.DiscriminatorBatch(seen(real_states), seen(fake_states))

        def disc_body(_, carry):
            disc, disc_opt = carry
            grads, m = jax.grad(losses.discriminator_loss, has_aux=True)(disc, batch, models.discriminator, hparams.r1)
            updates, disc_opt = gan_optim.update(grads, disc_opt, disc)
            return optax.apply_updates(disc, updates), disc_opt

        disc_opt0 = losses.set_hyperparams(state.disc_opt, hparams.lr, hparams.clip)
        disc, disc_opt = jax.lax.fori_loop(0, cfg.disc_steps, disc_body, (state.disc, disc_opt0))
        _, dm = losses.discriminator_loss(disc, batch, models.discriminator, hparams.r1)
        metrics.update(dm)
        state = state.replace(disc=disc, disc_opt=disc_opt)

        def gen_loss(cost_params, windows):
            fake, _ = generated(cost_params, windows[2])
            return losses.generator_loss(state.disc, seen(fake), models.discriminator,
                                         non_saturating=cfg.gen_objective == "non_saturating")
    elif cfg.algo in ("l2-mpc-s", "l2-mpc-sa"):
        def gen_loss(cost_params, windows):
            real_states, real_actions, starts = windows
            fake, fake_actions = generated(cost_params, starts)
            mask = jnp.asarray(models.mask)
            if cfg.algo == "l2-mpc-s":
                return losses.l2_mpc_s_loss(fake, real_states, stats=state.obs_stats, mask=mask)
            return losses.l2_mpc_sa_loss(losses.Trajectories(fake, fake_actions),
                                         losses.Trajectories(real_states, real_actions),
                                         stats=state.obs_stats, mask=mask)
    else:
        raise ValueError(f"unknown algo {cfg.algo!r}")

    # 5. Generator update through the MPC solutions, then Polyak mixing with the old parameters.
    def gen_body(i, carry):
        cost, cost_opt, _ = carry
        batch = draw(jax.random.fold_in(k_win, 2 + i)) if cfg.gen_windows == "fresh" else windows
        (loss, _), grads = jax.value_and_grad(gen_loss, has_aux=True)(cost, batch)
        updates, cost_opt = gan_optim.update(grads, cost_opt, cost)
        # The weight's own rate: Adam's step is ~lr whatever the gradient's size, so scale the step.
        updates = updates._replace(alpha_logit=updates.alpha_logit * hparams.alpha_lr_scale)
        return optax.apply_updates(cost, updates), cost_opt, loss

    cost_opt0 = losses.set_hyperparams(state.cost_opt, hparams.lr, hparams.clip)
    new_cost, cost_opt, g_loss = jax.lax.fori_loop(0, cfg.gen_steps, gen_body,
                                                   (state.cost, cost_opt0, jnp.float32(0)))
    cost = losses.polyak(state.cost, new_cost, hparams.polyak)
    metrics["gen_loss"] = g_loss
    metrics["cost_alpha"] = jax.nn.sigmoid(cost.alpha_logit)
    return state.replace(key=key, iteration=state.iteration + 1, cost=cost, cost_opt=cost_opt), metrics


def train(key: jax.Array, models: Models, hparams: HParams, physics, data: DemoData, *,
          progress: bool = False):
    """A whole run: :func:`init_state`, then ``n_mpc`` :func:`train_step` in a ``lax.scan``.

    ``models`` is static (close over it or mark it static under ``jit``); ``key``, ``hparams``,
    ``physics`` and ``data`` may be traced and batched, e.g. over seeds::

        run = jax.jit(jax.vmap(lambda k: train(k, models, hparams, physics, data)))

    With ``progress=True`` every iteration reports ``("iteration", iteration, metrics, key)`` to the
    listeners of :func:`listening` (a host callback; see there).

    Returns:
      ``(state, metrics)`` with each metric stacked over iterations, ``(n_mpc,)``.
    """
    state = init_state(key, models, hparams, data)

    def step(s, _):
        s, metrics = train_step(s, models, hparams, physics, data)
        if progress:  # the key rides along so that a vmapped run reports once per batch element
            jax.debug.callback(functools.partial(_emit, "iteration"), s.iteration, metrics, key)
        return s, metrics

    return jax.lax.scan(step, state, None, length=models.config.n_mpc)


def evaluate(key: jax.Array, models: Models, policy: MPCParams, physics, *, episodes: int, length: int,
             progress: bool = False):
    """The paper's evaluation: ``episodes`` rollouts of ``length`` steps in the real env.

    With ``progress=True`` the episodes run in about ten pieces (a scan over pieces: the same
    steps, the same returns), each reporting ``("evaluation", steps_done, length, key,
    mean_return_so_far)`` to the listeners of :func:`listening` (the episodes' mean of the reward
    summed over their first ``steps_done`` steps).

    Returns:
      ``(episodes,)`` undiscounted returns.
    """
    if not progress:
        _, _, rewards = env_rollouts(models, policy, physics, key, episodes, length)
        return rewards.sum(axis=1)
    start, advance = make_episode_chunks(models)
    piece = eval_piece(length)

    def body(carry, done):
        states, so_far = carry
        states, (_, _, rewards) = advance(policy, states, physics, piece)
        so_far = so_far + rewards.sum(axis=1)
        # The mean return so far is the event's payload, and it ties the callback to the piece: an
        # event built from the step count alone could (and did) fire when the piece began.
        jax.debug.callback(functools.partial(_emit, "evaluation"), done + piece, length, key, so_far.mean())
        return (states, so_far), rewards

    init = (start(key, physics, episodes), jnp.zeros((episodes,), jnp.float32))
    _, rewards = jax.lax.scan(body, init, jnp.arange(0, length, piece))
    return jnp.moveaxis(rewards, 0, 1).reshape(episodes, length).sum(axis=1)  # (pieces, E, piece) -> (E,)


def eval_piece(length: int) -> int:
    """The steps per evaluation piece: the smallest divisor of ``length`` that is at least a tenth."""
    return next(c for c in range(max(1, length // 10), length + 1) if length % c == 0)


def train_and_evaluate(key: jax.Array, eval_key: jax.Array, models: Models, hparams: HParams, physics,
                       data: DemoData, *, progress: bool = False):
    """A whole run and the paper's evaluation of it: ``(returns (eval_episodes,), metrics)``.

    Pure; ``jax.vmap`` it over seeds, hyperparameters and physics for a grid of runs in one
    compile (:func:`compiled_grid`). ``progress``: see :func:`train` and :func:`evaluate`.
    """
    cfg = models.config
    state, metrics = train(key, models, hparams, physics, data, progress=progress)
    returns = evaluate(eval_key, models, policy_of(state, hparams), physics,
                       episodes=cfg.eval_episodes, length=cfg.eval_len, progress=progress)
    return returns, metrics


# -------------------------------------------------------------------------- progress events

_LISTENERS: list[Callable[..., None]] = []


def _emit(event: str, *values) -> None:
    for fn in tuple(_LISTENERS):
        fn(event, *values)


@contextlib.contextmanager
def listening(fn: Callable[..., None] | None) -> Iterator[None]:
    """Within the block, ``fn(event, *values)`` receives the progress events of programs built with
    ``progress=True``: ``("iteration", iteration, metrics, key)`` after each training iteration and
    ``("evaluation", steps_done, length, key, mean_return_so_far)`` after each evaluation piece
    (``key``: the run's training or evaluation key), as arrays.

    Under ``jax.vmap`` over keys each event arrives once per batch element (JAX unrolls the
    callback over the mapped axis), in no fixed order across elements. The events come from host callbacks inside the
    compiled program; JAX does not write such programs to its persistent compilation cache.
    ``fn=None`` listens to nothing (so callers with an optional listener need no branch).
    """
    if fn is None:
        yield
        return
    _LISTENERS.append(fn)
    try:
        yield
    finally:
        _LISTENERS.remove(fn)


@functools.lru_cache(maxsize=16)
def compiled_grid(models: Models, batched: tuple[bool, bool] = (False, False), progress: bool = False):
    """``run(train_keys (G,), eval_keys (G,), hparams, physics, data) -> (returns (G, E), metrics)``:
    :func:`train_and_evaluate` vmapped over G runs, jitted once per configuration. ``batched`` says
    whether ``hparams`` and ``physics`` carry the leading G axis (else they are shared);
    ``progress`` whether the program reports to :func:`listening` (same results either way)."""
    axes = (0, 0, 0 if batched[0] else None, 0 if batched[1] else None, None)
    fn = lambda k, ek, hp, ph, data: train_and_evaluate(k, ek, models, hp, ph, data, progress=progress)  # noqa: E731
    return jax.jit(jax.vmap(fn, in_axes=axes))


@functools.lru_cache(maxsize=16)
def compiled_train_grid(models: Models, batched: tuple[bool, bool] = (False, False), progress: bool = False):
    """``run(train_keys (G,), hparams, physics, data) -> (states, metrics)``: :func:`train` vmapped
    over G runs, the first half of :func:`compiled_grid` as a program of its own, so that a caller can
    keep the trained states (checkpoints) before evaluating them with :func:`compiled_eval_grid`.
    ``batched`` and ``progress``: as for :func:`compiled_grid`."""
    axes = (0, 0 if batched[0] else None, 0 if batched[1] else None, None)
    fn = lambda k, hp, ph, data: train(k, models, hp, ph, data, progress=progress)  # noqa: E731
    return jax.jit(jax.vmap(fn, in_axes=axes))


@functools.lru_cache(maxsize=16)
def compiled_eval_grid(models: Models, batched: tuple[bool, bool] = (False, False), progress: bool = False):
    """``run(eval_keys (G,), states (G, ...), hparams, physics) -> returns (G, E)``: the paper's
    evaluation (:func:`evaluate`, ``eval_episodes`` x ``eval_len``) of G trained states, vmapped.
    With :func:`compiled_train_grid` it gives :func:`compiled_grid`'s returns (the same steps, in
    two programs; equal to float rounding)."""
    axes = (0, 0, 0 if batched[0] else None, 0 if batched[1] else None)
    cfg = models.config

    def fn(ek, state, hp, ph):
        return evaluate(ek, models, policy_of(state, hp), ph, episodes=cfg.eval_episodes, length=cfg.eval_len,
                        progress=progress)

    return jax.jit(jax.vmap(fn, in_axes=axes))


class Compiled(NamedTuple):
    """Jitted entry points of one configuration (see :func:`compiled`).

    Attributes:
      init: ``init(key, hparams, data) -> TrainState``.
      step: ``step(state, hparams, physics, data) -> (state, metrics)``.
      evaluate: ``evaluate(key, policy, physics, episodes, length) -> returns`` (the last two static).
      eval_start / eval_advance: the same evaluation in pieces (``agent.make_episode_chunks``;
        ``episodes`` and ``steps`` static), so a caller can show progress.
    """

    init: Callable
    step: Callable
    evaluate: Callable
    eval_start: Callable
    eval_advance: Callable


@functools.lru_cache(maxsize=32)
def compiled(models: Models) -> Compiled:
    """The jitted init, step and evaluation of ``models``, built once per process and reused, so
    that a resumed run or a second evaluation in the same process is not traced again."""
    start, advance = make_episode_chunks(models)
    return Compiled(
        init=jax.jit(lambda key, hparams, data: init_state(key, models, hparams, data)),
        step=jax.jit(lambda state, hparams, physics, data: train_step(state, models, hparams, physics, data)),
        evaluate=jax.jit(lambda key, policy, physics, episodes, length: evaluate(
            key, models, policy, physics, episodes=episodes, length=length), static_argnums=(3, 4)),
        eval_start=jax.jit(start, static_argnums=(2,)),
        eval_advance=jax.jit(advance, static_argnums=(3,)),
    )
