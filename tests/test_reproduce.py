"""The table reproduction at tiny sizes: records, resume, the markdown and the chart; evaluation's
relative reward and seed separation."""

import hashlib
import json
import os
import pathlib
import re

import numpy as np
import pytest

from ganmpc_jax import cli, config as config_lib, demos, evaluate, reproduce, runs

TINY = dict(num_demos=4, traj_len=20, n_pre=1, n_dyn=1, n_mpc=1, horizon=3, gen_len=3, batch_size=4,
            dyn_hidden=(16, 16), cost_hidden=(16, 16), policy_hidden=(16,), next_state_hidden=(16,),
            disc_hidden=8, ilqr_iterations=2, bc_epochs=1, ns_epochs=1, eval_episodes=3, eval_len=10)
# Static settings added since the first records (track_target, session 37; gen_windows, session 40;
# dyn_ensemble, session 44), listed here rather than read from reproduce._ADDED_CONFIG so that a key
# forgotten there fails.
STATIC_ADDED_SINCE = ("track_target", "gen_windows", "dyn_ensemble")


def test_relative_reward_and_eval_seeds():
    assert evaluate.relative_reward([400.0, 600.0], 800.0) == (pytest.approx(0.625), pytest.approx(0.125))
    assert evaluate.relative_reward([1.0], 0.0) == (None, None)
    rec = evaluate.record(np.array([1.0, 3.0]), 4.0, seed=5, length=10, wall_s=0.1)
    assert rec["relative_reward"] == pytest.approx(0.5) and rec["episodes"] == 2 and rec["returns"] == [1.0, 3.0]
    assert evaluate.eval_seed(0) != 0 and evaluate.eval_seed(3) - evaluate.eval_seed(0) == 3


def test_cells_come_from_the_task_config():
    labels = [c.label for c in reproduce.cells("cartpole", ["bc"])]
    assert labels == ["P1 C1 D1", "P3 C1 D1", "P2 C2 D1.5", "P3 C2.5 D1.5"]
    ch = reproduce.cells("cheetah", ["gan-mpc", "gan-mpc-partial"], variants=["M2 F0 B1"])
    assert [(c.algo, c.observed) for c in ch] == [("gan-mpc", "full"), ("gan-mpc-partial", "partial")]
    assert ch[0].paper == (0.136, 0.055) and dict(ch[0].physics) == {"torso_mass": 2.0, "broken_ankle": "front"}
    assert [c.paper for c in reproduce.cells("pendulum", ["gan-mpc"], ["P3"])] == [(0.553, 0.245)]
    # the paper's F0/B0 are "front"/"back"; a limp ankle (motor gone too) is not a paper row
    assert reproduce.label("cheetah", {"torso_mass": 1.5, "broken_ankle": "back"}) == "M1.5 F1 B0"
    assert reproduce.label("cheetah", {"torso_mass": 2.0, "broken_ankle": "front_limp"}) == "M2 Flimp B1"


@pytest.mark.slow  # a second compile (programs with host callbacks are not cached)
def test_a_cell_with_progress_reports_once_each_and_gives_the_same_numbers(tmp_path):
    from conftest import record_test_demos

    d = demos.load("cartpole", record_test_demos(tmp_path / "d" / "cartpole.npz", task="cartpole"))
    kw = dict(algos=["bc"], seeds=2, preset="smoke", overrides=TINY, variants=["P3 C2.5 D1.5"], demos=d)
    quiet = reproduce.reproduce("cartpole", out=tmp_path / "q", **kw)
    logs = []  # this run reports progress from inside its compiled call (host callbacks)
    loud = reproduce.reproduce("cartpole", out=tmp_path / "p", log=logs.append, quiet=False, **kw)
    assert loud[0]["seed_means"] == quiet[0]["seed_means"]
    def shown(prefix):  # the progress lines of one name, without the cell's other lines
        return [s[len(prefix):].split(" done")[0].split(" at")[0].strip() for s in logs
                if s.startswith(prefix) and ": trained in " not in s and "; saved" not in s]
    assert shown("  P3 C2.5 D1.5 bc:") == ["iteration 1/1"]  # once, not per seed
    for k in (0, 1):  # on a CPU the seeds are evaluated one call each (default_eval_together)
        assert shown(f"  P3 C2.5 D1.5 bc seed(s) {k}:") == [f"evaluation {j}/10 steps" for j in range(1, 11)]


def test_a_tiny_table_records_resumes_and_renders(tmp_path):
    from conftest import record_test_demos

    d = demos.load("cartpole", record_test_demos(tmp_path / "d" / "cartpole.npz", task="cartpole"))
    logs = []
    rows = ["P1 C1 D1", "P3 C2.5 D1.5"]
    recs = reproduce.reproduce("cartpole", algos=["bc"], seeds=2, out=tmp_path, preset="smoke", overrides=TINY,
                               variants=rows, demos=d, log=logs.append)
    assert [(r["label"], r["algo"]) for r in recs] == [(rows[0], "bc"), (rows[1], "bc")]
    for r in recs:
        assert len(r["seed_means"]) == 2 and r["seeds"] == [0, 1] and r["episodes"] == 3
        assert r["mean"] == pytest.approx(np.mean(r["seed_means"])) and r["std"] == pytest.approx(np.std(r["seed_means"]))
        for key in ("variant", "observed", "demonstrator_return", "wall_s", "device", "versions", "date"):
            assert key in r
        assert np.all(np.asarray(r["returns"]) > 0)  # cartpole's reward is positive at every step
    assert json.loads((tmp_path / "cartpole.json").read_text()) == json.loads(json.dumps(recs))
    again = reproduce.reproduce("cartpole", algos=["bc"], seeds=2, out=tmp_path, preset="smoke", overrides=TINY,
                                variants=rows, demos=d, log=logs.append)
    assert json.loads(json.dumps(again)) == json.loads(json.dumps(recs)) and sum("skipped" in s for s in logs) == 2  # resumed: nothing rerun
    # A record made with other settings (here: an older default learning rate) is stale: rerun, replaced.
    stale = json.loads((tmp_path / "cartpole.json").read_text())
    stale[1]["hparams"]["lr_bc"] = 123.0
    (tmp_path / "cartpole.json").write_text(json.dumps(stale))
    logs.clear()
    third = reproduce.reproduce("cartpole", algos=["bc"], seeds=2, out=tmp_path, preset="smoke", overrides=TINY,
                                variants=rows, demos=d, log=logs.append)
    assert sum("other settings: rerun" in s for s in logs) == 1 and len(third) == 2
    assert [r["label"] for r in third] == rows and third[1]["hparams"]["lr_bc"] == recs[1]["hparams"]["lr_bc"]
    # Rerun from the seeds the first run saved (not trained again): the same numbers.
    assert "trained_before" in third[1] and "trained_before" not in recs[1]
    assert third[1]["seed_means"] == recs[1]["seed_means"]
    seed_dirs = sorted((tmp_path / "runs" / "cartpole").glob("P3_C2.5_D1.5_bc_*/seed*"))
    assert [d.name for d in seed_dirs] == ["seed0", "seed1"] and (seed_dirs[1] / "checkpoints").is_dir()
    with pytest.raises(runs.RunError, match="in memory"):  # demonstrations passed as arrays: said, not guessed
        runs.load_state(seed_dirs[1])
    # Each seed's evaluation is saved as `ganmpc-jax eval` names it; a seed with one is not evaluated again,
    # one whose file is corrupt is (alone), and the cell comes out the same.
    cfg = reproduce._resolve(reproduce.cells("cartpole", ["bc"], [rows[1]])[0], "smoke", TINY)[0]
    saved = [json.loads(reproduce.seed_eval_path(f, cfg, k).read_text()) for k, f in enumerate(seed_dirs)]
    assert [e["seed"] for e in saved] == [1_000_000, 1_000_001] and saved[1]["returns"] == third[1]["returns"][1]
    reproduce.seed_eval_path(seed_dirs[0], cfg, 0).write_text('{"returns": [1.0')  # cut mid-write
    logs.clear()
    fourth = reproduce.reproduce("cartpole", algos=["bc"], seeds=2, out=tmp_path, preset="smoke", overrides=TINY,
                                 variants=[rows[1]], demos=d, log=logs.append, resume=False)
    assert any("unreadable" in s for s in logs) and any("seed(s) 1 evaluated before" in s and "evaluating [0]" in s
                                                         for s in logs)
    assert len(fourth[-1]["evaluated_before"]) == 1 and fourth[-1]["returns"][1] == third[1]["returns"][1]
    assert fourth[-1]["seed_means"] == pytest.approx(recs[1]["seed_means"], rel=1e-5)
    assert json.loads(reproduce.seed_eval_path(seed_dirs[0], cfg, 0).read_text())["seed"] == 1_000_000  # rewritten
    md = reproduce.write_markdown("cartpole", recs, tmp_path / "cartpole.md")
    assert "| P3 C2.5 D1.5 |" in md and "0.522" in md and "not run" in md  # paper BC there: 0.522
    # Every column of the paper's table shows, with the paper's number, though only BC was run.
    assert "| imitator | bc | l2-mpc-sa | l2-mpc-s | gan-mpc |" in md and "not run \\| 0.661" in md
    assert "(old settings)" not in md and "[" not in md.split("|---|")[1]
    assert "Settings changed from the task's defaults" in md and "ilqr_iterations=2" in md  # TINY's overrides
    old = reproduce.write_markdown("cartpole", stale, tmp_path / "old.md")
    assert old.count("(old settings)") == 2  # the marked cell and the legend
    # A setting added to TrainConfig after a record was made counts at its default: not stale ...
    before = [dict(r, config={k: v for k, v in r["config"].items() if k != "gen_start"}) for r in recs]
    assert "(old settings)" not in reproduce.write_markdown("cartpole", before, tmp_path / "before.md")
    # ... but a recorded value other than today's is (one that BC reads: below).
    other = [dict(recs[0], config=dict(recs[0]["config"], bc_epochs=7)), recs[1]]
    assert reproduce.write_markdown("cartpole", other, tmp_path / "other.md").count("(old settings)") == 2
    # A BC cell does not read the GAN's and the MPC cost's hyperparameters: a record made with another
    # polyak is current (BC computes the same); another lr_bc is still stale (above).
    polyak = [dict(recs[0], hparams=dict(recs[0]["hparams"], polyak=0.5)), recs[1]]
    assert "(old settings)" not in reproduce.write_markdown("cartpole", polyak, tmp_path / "polyak.md")
    assert not reproduce._is_stale(polyak[0], "cartpole")
    hp = recs[0]["hparams"]
    assert reproduce._hparams_it_reads(hp, "gan-mpc") == hp and "polyak" not in reproduce._hparams_it_reads(hp, "bc")
    # Nor the static settings only the MPC algorithms read: BC run with every one of them changed (but the
    # four a BC cell cannot take: state_mask is cheetah's, disc_input and gen_objective gan-mpc's,
    # track_target="nearest_demo" needs the stage_cost "track" changed below) gives the same numbers, so
    # a record whose config differs from today's only there is current (another bc_epochs is not: above).
    changed = dict(n_pre=2, k_rollouts=2, n_dyn=3, dyn_ensemble=2, n_mpc=2, horizon=4, gen_len=4, dyn_hidden=(8,), cost_hidden=(8,),
                   next_state_hidden=(8,), disc_hidden=4, activation="tanh", ilqr_iterations=3, ns_epochs=2,
                   disc_steps=3, gen_steps=2, cost_init_scale=0.5, action_ref="zero", gen_rollout="receding",
                   gen_start="replay", gen_windows="fresh", stage_cost="flow", mpc_guess="warm", ilqr_cost_tol=1e-3,
                   ilqr_line_search="backtracking", terminal_value=1.0, value_discount=0.9, value_bandwidth=0.5)
    assert set(changed) | {"state_mask", "disc_input", "gen_objective", "track_target"} == set(reproduce._STATIC_NOT_READ_BY_BC)
    alt = reproduce.reproduce("cartpole", algos=["bc"], seeds=2, out=tmp_path / "alt", preset="smoke",
                              overrides={**TINY, **changed}, variants=[rows[0]], demos=d)
    assert alt[0]["seed_means"] == pytest.approx(recs[0]["seed_means"], rel=1e-6)
    moved = dict(recs[0], config=dict(recs[0]["config"], **reproduce._as_json(changed)))
    assert not reproduce._is_stale(moved, "cartpole") and reproduce._is_stale(other[0], "cartpole")
    mixed = [dict(recs[0], device="NVIDIA H200"), recs[1]]
    assert "[NVIDIA H200]" in reproduce.write_markdown("cartpole", mixed, tmp_path / "mixed.md")
    reproduce.write_chart("cartpole", recs, tmp_path / "cartpole.png")
    assert (tmp_path / "cartpole.png").read_bytes()[:4] == b"\x89PNG"


def test_a_cell_cut_short_in_its_evaluation_keeps_the_seeds_it_finished(tmp_path, monkeypatch):
    """On a CPU a cell's seeds are evaluated one call each, each saved as its call ends: a cell stopped
    after its first seed's evaluation resumes with the second alone, to the numbers of one call of both."""
    from conftest import record_test_demos

    d = demos.load("cartpole", record_test_demos(tmp_path / "d" / "cartpole.npz", task="cartpole"))
    kw = dict(algos=["bc"], seeds=2, preset="smoke", overrides=TINY, variants=["P3 C2.5 D1.5"], demos=d)
    assert reproduce.default_eval_together(3) == 1  # this suite runs on a CPU
    together = reproduce.reproduce("cartpole", out=tmp_path / "all", eval_together=2, **kw)
    saved = reproduce.write_seed_eval
    calls = []

    def stop_after_the_first(*a, **k):
        calls.append(k["seeds_together"])
        if len(calls) > 1:
            raise KeyboardInterrupt  # the session ends while the second seed's result is being saved
        return saved(*a, **k)

    monkeypatch.setattr(reproduce, "write_seed_eval", stop_after_the_first)
    with pytest.raises(KeyboardInterrupt):
        reproduce.reproduce("cartpole", out=tmp_path / "cut", **kw)
    monkeypatch.setattr(reproduce, "write_seed_eval", saved)
    assert calls == [1, 1] and not (tmp_path / "cut" / "cartpole.json").exists()
    logs = []
    resumed = reproduce.reproduce("cartpole", out=tmp_path / "cut", log=logs.append, **kw)
    assert any("trained before" in s for s in logs)
    assert any("seed(s) 0 evaluated before" in s and "evaluating [1]" in s for s in logs)
    assert resumed[0]["seed_means"] == pytest.approx(together[0]["seed_means"], rel=1e-5)
    assert [e["seeds_together"] for e in resumed[0]["evaluated_before"]] == [1]
    with pytest.raises(ValueError, match="eval_together"):
        reproduce.run_cell(reproduce.cells("cartpole", ["bc"], ["P1 C1 D1"])[0], seeds=1, preset="smoke",
                           overrides=TINY, demos=d, runs_dir=tmp_path / "bad", eval_together=0)


def test_cell_progress_waits_for_every_seed_and_averages():
    lines = []
    prog = reproduce.CellProgress("P3 gan-mpc", seeds=2, iterations=10, log=lines.append)
    key = np.zeros(2, np.uint32)
    prog("iteration", np.int32(1), {"rollout_return": np.float32(10.0), "cost_alpha": np.float32(0.5)}, key)
    assert lines == []  # one seed of two: nothing yet
    prog("evaluation", np.int32(100), np.int32(1000), key, np.float32(40.0))
    prog("iteration", np.int32(1), {"rollout_return": np.float32(30.0), "cost_alpha": np.float32(0.5)}, key)
    assert len(lines) == 1 and "iteration 1/10" in lines[0] and "rollout_return 20 " in lines[0]
    assert "cost_alpha 0.5" in lines[0] and "disc_accuracy" not in lines[0]
    prog("evaluation", np.int32(100), np.int32(1000), key, np.float32(60.0))
    assert "evaluation 100/1000 steps" in lines[1] and "mean return so far 50" in lines[1]
    bc = reproduce.CellProgress("P3 bc", seeds=1, iterations=10, log=lines.append)
    bc("iteration", np.int32(1), {}, key)  # BC reports no metrics: no empty "seed means:"
    assert "P3 bc: iteration 1/10 done at" in lines[-1] and "seed means" not in lines[-1]


@pytest.mark.parametrize("argv, needle", [
    (["reproduce", "--table", "pendulum", "--algos", "bc,nope"], "--algos"),
    (["reproduce", "--table", "pendulum", "--algos", ","], "--algos: empty"),
    (["reproduce", "--table", "pendulum", "--variants", "P9"], "--variants"),
    (["reproduce", "--table", "pendulum", "--seeds", "0"], "--seeds"),
    (["reproduce", "--table", "pendulum", "--set", "nope=1"], "--set"),
    (["reproduce", "--table", "pendulum", "--set", "action_weight=nan"], "--set"),
    (["reproduce", "--table", "pendulum,nope"], "--table: unknown ['nope']"),
    (["reproduce", "--table", ","], "--table: unknown"),
    (["reproduce", "--table", "all", "--variants", "P1"], "--variants"),
    (["reproduce", "--table", "pendulum", "--eval-together", "0"], "--eval-together: '0': a whole number >= 1 or all"),
    (["reproduce", "--table", "pendulum", "--eval-together", "two"], "--eval-together"),
])
def test_reproduce_bad_input_is_one_line(argv, needle, capsys, tmp_path):
    assert cli.main(argv + ["--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


def test_table_list_keeps_its_order_and_all_is_the_papers():
    assert cli._tables("all") == ["cartpole", "pendulum", "cheetah"]
    assert cli._tables("pendulum, cartpole,pendulum") == ["pendulum", "cartpole"]


def test_algos_given_are_run_as_given_and_the_default_is_every_column_of_the_table():
    columns = lambda task, algos: list(dict.fromkeys(c.algo for c in reproduce.cells(task, algos)))  # noqa: E731
    assert columns("cheetah", ["gan-mpc"]) == ["gan-mpc"]
    assert columns("cheetah", list(reproduce.ALGOS)) == ["bc", "l2-mpc-sa", "l2-mpc-s", "gan-mpc", "gan-mpc-partial"]
    assert columns("pendulum", list(reproduce.ALGOS)) == ["bc", "l2-mpc-sa", "l2-mpc-s", "gan-mpc"]


def test_reproduce_several_tables_skips_those_without_a_cell(capsys, tmp_path):
    # gan-mpc-partial exists only in the cheetah table: both tables are visited, neither trains
    argv = ["reproduce", "--table", "cartpole,pendulum", "--algos", "gan-mpc-partial", "--out", str(tmp_path)]
    assert cli.main(argv) == 0
    err = capsys.readouterr().err
    assert "cartpole: no cell" in err and "pendulum: no cell" in err
    assert not list(tmp_path.glob("*.json"))


def test_a_variant_whose_definition_changed_is_neither_resumed_nor_current():
    """The cheetah's ``broken_ankle`` is at revision 2 (session 33: the spring only, not the motor
    too): a broken-ankle record without that revision is stale and its cell gets a new folder; an
    intact cheetah's record and folder are what they were (revision 1 everywhere else)."""
    assert config_lib.physics_revision("cheetah", {"broken_ankle": "front"}) == 2
    assert config_lib.physics_revision("cheetah", {"torso_mass": 2.0, "broken_ankle": None}) == 1
    assert config_lib.physics_revision("pendulum", {"pole_mass": 3.0}) == 1
    with pytest.raises(ValueError, match="broken_ankle must be one of"):
        config_lib.physics_revision("cheetah", {"broken_ankle": "left"})
    recs = {r["label"]: r for r in json.loads((pathlib.Path(__file__).parents[1] / "results" / "cheetah.json").read_text())
            if r["algo"] == "bc"}
    intact = recs["M1.5 F1 B1"]
    assert not reproduce._is_stale(intact, "cheetah") and not reproduce._is_stale(dict(intact, physics_revision=1), "cheetah")
    assert reproduce._is_stale(dict(intact, physics_revision=2), "cheetah")
    broken = dict(intact, label="M1.5 F0 B1", variant={"broken_ankle": "front", "torso_mass": 1.5})
    assert reproduce._is_stale(broken, "cheetah") and not reproduce._is_stale(dict(broken, physics_revision=2), "cheetah")
    for label, renamed in (("M1.5 F0 B1", True), ("M1.5 F1 B1", False)):
        cell = reproduce.cells("cheetah", ["bc"], [label])[0]
        cfg, hp = reproduce._resolve(cell, "paper", {})
        before = {k: v for k, v in hp.to_dict().items() if k != "alpha_lr_scale"}  # as hparams were then
        config = {k: v for k, v in reproduce._what_it_computes(cfg.to_dict()).items()
                  if k not in STATIC_ADDED_SINCE}  # as then
        key = json.dumps(dict(config=config, hparams=before,
                              physics=dict(cell.physics)), sort_keys=True)  # the folder's key under revision 1
        old_name = f"{label.replace(' ', '_')}_bc_{hashlib.sha256(key.encode()).hexdigest()[:10]}"
        assert (reproduce.cell_dir("runs", cell, cfg, hp).name != old_name) == renamed, label


def test_a_table_says_what_the_papers_cells_may_be(tmp_path):
    """A task file's ``table.note`` (where the paper's imitators may not be the bodies their labels
    name) heads that table's markdown, above the cells; a table without one gets no extra paragraph."""
    results = pathlib.Path(__file__).parents[1] / "results"
    note = config_lib.paper_table_note("cheetah")
    assert note and "int()" in note and "1.446" in note
    md = reproduce.write_markdown("cheetah", json.loads((results / "cheetah.json").read_text()), tmp_path / "c.md")
    head, cells_ = md.split("| imitator |", 1)
    assert note in head and note not in cells_ and (tmp_path / "c.md").read_text() == md
    assert config_lib.paper_table_note("pendulum") is None
    md = reproduce.write_markdown("pendulum", json.loads((results / "pendulum.json").read_text()), tmp_path / "p.md")
    assert md.split("| imitator |")[0].count("\n\n") == 2  # the title and the legend only


def test_a_hyperparameter_added_since_keeps_earlier_records_and_folders_at_its_default():
    """``alpha_lr_scale`` came after the committed tables: their records (no such key) are current
    and their seed folders keep their names at its default 1; another value is another cell."""
    recs = [r for r in json.loads((pathlib.Path(__file__).parents[1] / "results" / "pendulum.json").read_text())
            if r["algo"] == "gan-mpc" and r["label"] == "P3"]
    assert recs and "alpha_lr_scale" not in recs[0]["hparams"]
    rec = recs[0]
    cell = reproduce.cells("pendulum", ["gan-mpc"], ["P3"])[0]
    cfg, hp = reproduce._resolve(cell, rec["preset"], rec["overrides"])
    assert reproduce._same_settings(rec, cell, len(rec["seeds"]), rec["preset"], rec["overrides"],
                                    (cfg.to_dict(), hp.to_dict()))
    assert not set(STATIC_ADDED_SINCE) & set(rec["config"])  # static settings added since, the same way
    then = {k: v for k, v in reproduce._what_it_computes(cfg.to_dict()).items()
            if k not in STATIC_ADDED_SINCE}
    key = json.dumps(dict(config=then, hparams=rec["hparams"], physics=dict(cell.physics)), sort_keys=True)
    assert reproduce.cell_dir("runs", cell, cfg, hp).name == f"P3_gan-mpc_{hashlib.sha256(key.encode()).hexdigest()[:10]}"
    cfg_t, hp_t = reproduce._resolve(cell, rec["preset"], dict(rec["overrides"], stage_cost="track", track_target="nearest_demo"))
    cfg_s, hp_s = reproduce._resolve(cell, rec["preset"], dict(rec["overrides"], stage_cost="track"))
    assert reproduce.cell_dir("runs", cell, cfg_t, hp_t) != reproduce.cell_dir("runs", cell, cfg_s, hp_s)
    cfg_f, hp_f = reproduce._resolve(cell, rec["preset"], dict(rec["overrides"], gen_windows="fresh"))
    assert reproduce.cell_dir("runs", cell, cfg_f, hp_f) != reproduce.cell_dir("runs", cell, cfg, hp)
    cfg_e, hp_e = reproduce._resolve(cell, rec["preset"], dict(rec["overrides"], dyn_ensemble=5))
    assert reproduce.cell_dir("runs", cell, cfg_e, hp_e) != reproduce.cell_dir("runs", cell, cfg, hp)
    over = dict(rec["overrides"], alpha_lr_scale=100.0)
    cfg2, hp2 = reproduce._resolve(cell, rec["preset"], over)
    assert hp2.alpha_lr_scale == 100.0
    assert not reproduce._same_settings(rec, cell, len(rec["seeds"]), rec["preset"], rec["overrides"],
                                        (cfg2.to_dict(), hp2.to_dict()))
    assert reproduce.cell_dir("runs", cell, cfg2, hp2) != reproduce.cell_dir("runs", cell, cfg, hp)
    # BC never reads it: a BC record stays current whatever it is
    bc = [r for r in json.loads((pathlib.Path(__file__).parents[1] / "results" / "pendulum.json").read_text())
          if r["algo"] == "bc" and r["label"] == "P3"][0]
    bc_cell = reproduce.cells("pendulum", ["bc"], ["P3"])[0]
    cfg3, hp3 = reproduce._resolve(bc_cell, bc["preset"], dict(bc["overrides"], alpha_lr_scale=100.0))
    assert reproduce._same_settings(bc, bc_cell, len(bc["seeds"]), bc["preset"], bc["overrides"],
                                    (cfg3.to_dict(), hp3.to_dict()))


def test_how_episodes_share_the_device_changes_neither_a_cells_folder_nor_its_record():
    """``episode_batching`` changes how evaluation runs, not what it computes: saved seeds and
    records made with ``vmap`` still count for a cell evaluated with ``map``."""
    cell = reproduce.cells("pendulum", ["gan-mpc"], ["P2"])[0]
    folders, settings = set(), {}
    for batching in ("vmap", "map"):
        cfg, hp = reproduce._resolve(cell, "paper", {"episode_batching": batching})
        folders.add(reproduce.cell_dir("runs", cell, cfg, hp).name)
        settings[batching] = (cfg.to_dict(), hp.to_dict())
    assert len(folders) == 1
    over = {"episode_batching": "map"}
    rec = dict(algo="gan-mpc", variant={"pole_mass": 2.0}, preset="paper", seeds=[0, 1, 2], overrides=over,
               config=settings["vmap"][0], hparams=settings["vmap"][1])
    assert reproduce._same_settings(rec, cell, 3, "paper", over, settings["map"])
    cfg, _ = reproduce._resolve(cell, "paper", {"episode_batching": "map", "terminal_value": 0.0})
    assert not reproduce._same_settings(rec, cell, 3, "paper", over, (cfg.to_dict(), settings["map"][1]))


def test_merge_gathers_cells_run_apart_and_refuses_bad_files(tmp_path, capsys):
    """``reproduce --merge``: cells recorded in separate --out folders join one table, a newer record
    of a cell replacing the older in place; a corrupt or foreign file is refused before anything is
    written. The records are the committed pendulum table's (real runs)."""
    from ganmpc_jax.errors import TableError

    recs = json.loads((pathlib.Path(__file__).parents[1] / "results" / "pendulum.json").read_text())
    assert len(recs) >= 3
    main, side = tmp_path / "main", tmp_path / "side"
    main.mkdir(), side.mkdir()
    (main / "pendulum.json").write_text(json.dumps(recs[:2]))
    newer = dict(recs[0], mean=recs[0]["mean"] + 0.5)  # a rerun of the first cell
    (side / "pendulum.json").write_text(json.dumps([newer, *recs[2:]]))
    merged = reproduce.merge("pendulum", main, [side])
    assert [r["mean"] for r in merged] == [newer["mean"], recs[1]["mean"], *(r["mean"] for r in recs[2:])]
    assert json.loads((main / "pendulum.json").read_text()) == merged
    before = (main / "pendulum.json").read_text()
    (side / "pendulum.json").write_text('[{"algo": "bc"')  # cut mid-write
    with pytest.raises(TableError, match="side/pendulum.json: not a readable table file"):
        reproduce.merge("pendulum", main, [side])
    cart = json.loads((pathlib.Path(__file__).parents[1] / "results" / "cartpole.json").read_text())
    (side / "pendulum.json").write_text(json.dumps(cart[:1]))
    with pytest.raises(TableError, match="which the pendulum table does not have"):
        reproduce.merge("pendulum", main, [side])
    assert (main / "pendulum.json").read_text() == before  # nothing written by a refused merge
    # The CLI: merges and renders; a missing folder or a flag --merge would ignore is one error line.
    (side / "pendulum.json").write_text(json.dumps([newer]))
    assert cli.main(["reproduce", "--table", "pendulum", "--merge", str(side), "--out", str(main)]) == 0
    assert (main / "pendulum.md").is_file() and "| P1 |" in capsys.readouterr().out
    assert cli.main(["reproduce", "--table", "pendulum", "--merge", str(tmp_path / "nope"), "--out", str(main)]) == 2
    assert cli.main(["reproduce", "--table", "pendulum", "--merge", str(side), "--set", "gamma=2", "--out", str(main)]) == 2
    assert cli.main(["reproduce", "--table", "cartpole", "--merge", str(side), "--out", str(main)]) == 2
    err = capsys.readouterr().err
    assert "no such folder" in err and "would be ignored" in err and "hold no cartpole.json" in err


def test_keep_cells_copies_a_cells_records_and_merges_it(tmp_path, capsys):
    """``bin/keep_cells.py``: a cell folder run outside the repository (a ``reproduce --out``) has
    its table file, log and per-seed JSON records copied (not its checkpoints) and is merged into
    the table; an unfinished folder (no table file) stops it before anything is copied or merged."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("keep_cells", pathlib.Path(__file__).parents[1] / "bin" / "keep_cells.py")
    keep_cells = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(keep_cells)
    recs = json.loads((pathlib.Path(__file__).parents[1] / "results" / "pendulum.json").read_text())
    cell, results, dest = tmp_path / "cells" / "c1", tmp_path / "results", tmp_path / "notes"
    seed = cell / "runs" / "pendulum" / "P3_gan-mpc_abc" / "seed0"
    (seed / "checkpoints").mkdir(parents=True)
    for name in ("config.json", "metrics.json", "trained.json", "eval-16x1000.json"):
        (seed / name).write_text("{}")
    (seed / "checkpoints" / "big").write_text("x")
    (cell / "pendulum.json").write_text(json.dumps(recs[:1]))
    (tmp_path / "cells" / "c1.log").write_text("log")
    unfinished = tmp_path / "cells" / "c2"
    unfinished.mkdir()
    assert keep_cells.main(["--table", "pendulum", "--dest", str(dest), "--results", str(results), str(cell), str(unfinished)]) == 2
    assert not dest.exists() and not results.exists()
    assert "no pendulum.json in" in capsys.readouterr().err
    assert keep_cells.main(["--table", "pendulum", "--dest", str(dest), "--results", str(results), str(cell)]) == 0
    kept = sorted(str(p.relative_to(dest)) for p in dest.rglob("*") if p.is_file())
    run = "c1/P3_gan-mpc_abc/seed0"
    assert kept == [f"{run}/config.json", f"{run}/eval-16x1000.json", f"{run}/metrics.json", f"{run}/trained.json",
                    "c1/pendulum.json", "c1/reproduce.log"]
    assert json.loads((results / "pendulum.json").read_text()) == recs[:1] and (results / "pendulum.md").is_file()


def test_a_run_folder_keeps_the_physics_it_was_trained_with(tmp_path, capsys):
    """A run folder records ``physics_revision``; one of an older revision evaluates, renders and
    resumes as what it was trained on (the cheetah's ``back`` of revision 1 is today's
    ``back_limp``), one that records none while setting a changed keyword is refused with what to
    add, and a resume under the keyword's new meaning is refused."""
    today = config_lib.physics_today
    assert today("cheetah", {"broken_ankle": "back", "torso_mass": 2.0}, 1) == {"broken_ankle": "back_limp", "torso_mass": 2.0}
    assert today("cheetah", {"broken_ankle": "back"}, 2) == {"broken_ankle": "back"}
    assert today("cheetah", {"broken_ankle": "back", "torso_mass": 2.0}, 2) == {"broken_ankle": "back", "torso_mass": 2.0}
    assert today("cheetah", {"broken_ankle": None}, 1) == {"broken_ankle": None}
    assert today("pendulum", {"pole_mass": 3.0}, 1) == {"pole_mass": 3.0}
    with pytest.raises(ValueError, match="knows revision 2 at most"):
        today("cheetah", {"broken_ankle": "back"}, 3)
    with pytest.raises(ValueError, match="knows revision 1 at most"):
        today("cheetah", {"torso_mass": 2.0}, 2)
    with pytest.raises(ValueError, match="unknown physics keyword"):
        today("cheetah", {"pole_mass": 2.0}, 1)
    with pytest.raises(ValueError, match="whole number >= 1"):
        today("cheetah", {"broken_ankle": "back"}, 0)

    physics = {"broken_ankle": "back"}
    cfg, hp = config_lib.resolve("cheetah", "gan-mpc", "paper", {}, physics=physics)
    resolved = dict(config=cfg.to_dict(), hparams=hp.to_dict(), physics=physics, seed=0, preset="paper", demos=None)
    with pytest.raises(runs.RunError, match='records no physics_revision.*add "physics_revision": 1'):
        runs.physics_of(resolved)
    assert runs.physics_of(dict(resolved, physics={"torso_mass": 2.0})) == {"torso_mass": 2.0}
    assert runs.settings_of(dict(resolved, physics_revision=1))[2] == {"broken_ankle": "back_limp"}

    out = tmp_path / "run"
    out.mkdir()
    for revision, flag, match in ((None, "back", "records no physics_revision"),
                                  (1, "back", r"physics: that run's \{'broken_ankle': 'back_limp'\} \(recorded as "
                                              r"\{'broken_ankle': 'back'\}")):
        (out / "config.json").write_text(json.dumps(resolved if revision is None else dict(resolved, physics_revision=revision)))
        argv = ["train", "--task", "cheetah", "--broken-ankle", flag, "--out", str(out), "--resume"]
        assert cli.main(argv) == 2
        assert re.search(match, capsys.readouterr().err), revision

    # a sweep's point: trained under revision 1 as "back", asked for as today's "back_limp": the same run
    from ganmpc_jax import sweep

    # (folders named after each point's physics; each holds a run trained under revision 1 as "back")
    kw = dict(config=cfg.to_dict(), hparams=[hp.to_dict()], preset="paper", demos=None)
    for ankle, same in (("back_limp", True), ("back", False)):
        point = dict(physics={"broken_ankle": ankle}, hparams={}, seed=0)
        folder = tmp_path / ankle / sweep._name(point)
        folder.mkdir(parents=True)
        (folder / "trained.json").write_text("{}")
        (folder / "config.json").write_text(json.dumps(dict(resolved, physics_revision=1)))
        if same:
            assert sweep.trained_points(tmp_path / ankle, [point], **kw)
        else:
            with pytest.raises(runs.RunError, match="trained with other settings.*physics differ"):
                sweep.trained_points(tmp_path / ankle, [point], **kw)


def test_gan_mpc_is_compared_with_each_baseline_seed_for_seed(tmp_path):
    """``compare_rows``: per row, GAN-MPC's seed means minus each baseline's, paired by training seed;
    `above` only at every seed and by more than the differences' spread, `below` likewise, else
    `level`; cells of different seeds are not paired. The markdown says how many rows GAN-MPC wins."""
    def rec(lab, algo, means, seeds=(0, 1, 2), device="cpu"):
        return dict(label=lab, algo=algo, mean=float(np.mean(means)), std=float(np.std(means)),
                    seed_means=list(means), seeds=list(seeds), device=device)

    recs = [rec("P1", "gan-mpc", [0.50, 0.60, 0.70]), rec("P1", "bc", [0.40, 0.50, 0.60]),   # +0.1 at each: above
            rec("P1", "l2-mpc-s", [0.55, 0.58, 0.69]),                                       # 2/3 above: level
            rec("P2", "gan-mpc", [0.30, 0.30, 0.30]), rec("P2", "bc", [0.40, 0.41, 0.39]),   # -0.1 at each: below
            rec("P2", "l2-mpc-sa", [0.20, 0.20, 0.20], seeds=(3, 4, 5)),                      # other seeds: unpaired
            rec("P3", "gan-mpc", [0.30, 0.31, 0.32]), rec("P3", "bc", [0.10, 0.11, 0.12], device="gpu"),
            rec("P4", "bc", [0.1, 0.1, 0.1])]                                                # no GAN-MPC: no entry
    found = {(c["label"], c["baseline"]): c for c in reproduce.compare_rows("pendulum", recs)}
    assert set(found) == {("P1", "bc"), ("P1", "l2-mpc-s"), ("P2", "bc"), ("P2", "l2-mpc-sa"), ("P3", "bc")}
    assert found["P1", "bc"]["verdict"] == "above" and found["P1", "bc"]["diff"] == pytest.approx(0.1)
    assert found["P1", "l2-mpc-s"]["verdict"] == "level" and found["P1", "l2-mpc-s"]["above"] == 2
    assert found["P2", "bc"]["verdict"] == "below" and found["P2", "l2-mpc-sa"]["verdict"] == "unpaired"
    assert found["P2", "l2-mpc-sa"]["diff"] == pytest.approx(0.1) and found["P3", "bc"]["devices_differ"]
    # A steady lead smaller than its spread is level, not above.
    shaky = [rec("P1", "gan-mpc", [0.50, 0.60, 0.70]), rec("P1", "bc", [0.49, 0.40, 0.69])]
    assert reproduce.compare_rows("pendulum", shaky)[0]["verdict"] == "level"
    # A diverged seed gets no verdict, and the markdown names it.
    nan = [rec("P1", "gan-mpc", [0.50, float("nan"), 0.70]), rec("P1", "bc", [0.40, 0.50, 0.60])]
    (c,) = reproduce.compare_rows("pendulum", nan)
    assert c["verdict"] == "not finite" and c["nonfinite_seeds"] == [1] and c["above"] is None
    assert "| P1 | gan-mpc | no verdict: seed 1 not finite |" in reproduce.write_markdown("pendulum", nan, tmp_path / "n.md")
    md = reproduce.write_markdown("pendulum", recs, tmp_path / "p.md")
    table = md.split("## GAN-MPC against each baseline, row by row")[1]
    assert "above every baseline run in 1 of the 3 rows" in table  # P3 (bc only, won); P1 lost to l2-mpc-s's spread
    assert "| P1 | gan-mpc | +0.100 (3/3): above | not run | -0.007 (2/3): level |" in table
    assert "| P2 | gan-mpc | -0.100 (0/3): below | +0.100, seeds differ | not run |" in table
    assert "[devices differ]" in table.split("| P3 |")[1] and "| P4 |" not in table


def test_table_cells_script_checks_its_arguments_and_logs_each_cells_real_status(tmp_path):
    """``bin/table_cells.sh``: a wrong table or a snapshot without ``ganmpc_jax/`` is refused (exit 2,
    named); each cell's ``end`` line carries the exit status of its ``reproduce`` (here a stand-in
    package in the snapshot that exits 3 after writing the arguments it got)."""
    import subprocess

    script = pathlib.Path(__file__).parents[1] / "bin" / "table_cells.sh"
    bad = subprocess.run(["bash", str(script), "hopper", str(tmp_path), "a|b|c"], capture_output=True, text=True)
    assert bad.returncode == 2 and "TABLE 'hopper' is not one of" in bad.stderr
    bad = subprocess.run(["bash", str(script), "pendulum", str(tmp_path), "a|b|c"], capture_output=True, text=True)
    assert bad.returncode == 2 and "holds no ganmpc_jax/" in bad.stderr
    pkg = tmp_path / "snap" / "ganmpc_jax"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "cli.py").write_text("import sys\nprint(' '.join(sys.argv[1:]))\nsys.exit(3)\n")
    cells = tmp_path / "cells"
    done = subprocess.run(["bash", str(script), "pendulum", str(pkg.parent), "gan-mpc|P4|f1"], capture_output=True,
                          text=True, env=dict(os.environ, CELLS_DIR=str(cells), CELL_SET="n_dyn=20"))
    assert done.returncode == 0 and re.search(r"end f1 rc 3$", done.stdout.strip()), done.stdout + done.stderr
    assert (cells / "f1.log").read_text().split() == ["reproduce", "--table", "pendulum", "--algos", "gan-mpc",
                                                      "--variants", "P4", "--seeds", "3", "--set", "n_dyn=20",
                                                      "--out", "f1"]
