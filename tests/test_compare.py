"""`ganmpc-jax compare`: sweep folders against a base sweep, seed for seed, by the project's rule
(:func:`ganmpc_jax.compare.paired_verdict`, also the tables' row comparison). Reads JSON only."""

import json

import pytest

from ganmpc_jax import cli, compare


@pytest.mark.parametrize("diffs, verdict, above", [
    ([0.02, 0.03, 0.025], "above", 3),
    ([0.2, 0.001, 0.001], "level", 3),     # higher at every seed, but by less than the spread
    ([0.05, -0.01, 0.04], "level", 2),
    ([-0.02, -0.03, -0.025], "below", 0),
    ([0.0, 0.0], "level", 0),
])
def test_paired_verdict(diffs, verdict, above):
    v = compare.paired_verdict(diffs)
    assert (v["verdict"], v["above"], v["n"]) == (verdict, above, len(diffs))
    assert v["diff"] == pytest.approx(sum(diffs) / len(diffs))


@pytest.mark.parametrize("bad", [[], [0.1, float("nan")]])
def test_paired_verdict_refuses_no_or_non_finite_differences(bad):
    with pytest.raises(ValueError, match="finite differences"):
        compare.paired_verdict(bad)


def _sweep(folder, rels, *, task="cheetah", hparams=None, settings=None, device="cpu"):
    """A summary.json as `ganmpc-jax sweep` writes it (the fields compare reads), seeds 100, 101, ..."""
    folder.mkdir(parents=True)
    runs = [dict(name=f"s{100 + i}", physics={"torso_mass": 2.0}, hparams=hparams or {}, seed=100 + i,
                 relative_reward=r) for i, r in enumerate(rels)]
    (folder / "summary.json").write_text(json.dumps(dict(task=task, algo="gan-mpc", settings=settings or {},
                                                         device=device, runs=runs)))
    return folder


def test_arms_against_a_base_seed_for_seed(tmp_path, capsys):
    base = _sweep(tmp_path / "base", [0.10, 0.07, 0.06])
    up = _sweep(tmp_path / "up", [0.13, 0.09, 0.09], settings={"disc_steps": 20})
    mixed = _sweep(tmp_path / "mixed", [0.20, 0.05, None], hparams={"lr": 1e-4}, device="NVIDIA H100")
    found = compare.compare_sweeps(base, [up, mixed])
    assert [c["verdict"] for c in found] == ["above", "level"]
    assert found[0]["seeds"] == [100, 101, 102] and found[0]["diffs"] == pytest.approx([0.03, 0.02, 0.03])
    assert found[1]["seeds"] == [100, 101]  # a seed without a relative reward is left out of the pairing
    assert found[1]["devices_differ"] and not found[0]["devices_differ"]
    assert cli.main(["compare", str(base), str(up), str(mixed), "--json", str(tmp_path / "out" / "c.json")]) == 0
    md = capsys.readouterr().out
    assert "| disc_steps=20 |" in md and "| 0.100 / 0.070 / 0.060 | 0.130 / 0.090 / 0.090 | +0.027 +- 0.005 | 3/3 | above |" in md
    assert "level [devices differ] |" in md
    assert json.loads((tmp_path / "out" / "c.json").read_text())[0]["verdict"] == "above"


def test_compare_bad_input_is_one_line(tmp_path, capsys):
    base = _sweep(tmp_path / "base", [0.1, 0.2])
    (tmp_path / "cut").mkdir()
    (tmp_path / "corrupt").mkdir()
    (tmp_path / "corrupt" / "summary.json").write_text("{")
    pend = _sweep(tmp_path / "pend", [0.1, 0.2], task="pendulum")
    other = tmp_path / "other"
    other.mkdir()
    (other / "summary.json").write_text(json.dumps(dict(task="cheetah", runs=[dict(
        physics={"torso_mass": 2.0}, hparams={}, seed=7, relative_reward=0.1)])))
    for arm, needle in [(tmp_path / "cut", "not a finished sweep (no summary.json)"),
                        (tmp_path / "corrupt", "not a sweep summary"),
                        (pend, "a pendulum sweep; the base"),
                        (other, "no seed in common")]:
        assert cli.main(["compare", str(base), str(arm)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0] and str(arm) in err[0], err
