"""cadent.Recorder: external runs in the CLI's schema, refusals, and
`cadent plot` treating them as methods (marked external)."""

import json

import pytest

import cadent
from cadent.cli import run

ENV = "dungeon_quest"


def record(out, method="py_method", seed=0, n=5, **kw):
    with cadent.Recorder(out, ENV, method, seed, config={"alpha": 0.5}, **kw) as rec:
        for i in range(n):
            rec.episode(-3.0 + i, 30 + i, False, 0, intrinsic_return=0.5)
    return rec


def test_files_are_in_the_cli_schema(tmp_path):
    rec = record(tmp_path)
    assert rec.closed
    csv = (tmp_path / ENV / "py_method" / "seed-0.csv").read_text().splitlines()
    assert csv[0] == "episode,return,steps,cumulative_steps,success,final_dfa_state,intrinsic_return,mean_trust"
    assert csv[1] == "0,-3,30,30,0,start,0.5," or csv[1].startswith("0,-3,30,30,0,")
    m = json.loads((tmp_path / ENV / "py_method" / "seed-0.json").read_text())
    assert m["method"] == "py_method" and m["episodes"] == 5 and m["env"] == ENV
    assert m["external"]["config"] == {"alpha": 0.5}
    assert m["external"]["recorder"].startswith("cadent.Recorder")
    names = sorted(p.name for p in (tmp_path / ENV / "py_method").iterdir())
    assert names == ["seed-0.csv", "seed-0.json"], "no temporary files left"


def test_refusals(tmp_path):
    with pytest.raises(ValueError, match="method.*built-in"):
        cadent.Recorder(tmp_path, ENV, "ad_potential", 0)
    with pytest.raises(ValueError, match="method"):
        cadent.Recorder(tmp_path, ENV, "a/b", 0)
    with pytest.raises(ValueError, match="config"):
        cadent.Recorder(tmp_path, ENV, "m", 0, config={"f": object()})
    rec = cadent.Recorder(tmp_path, ENV, "m", 0)
    with pytest.raises(ValueError, match="final_dfa_state"):
        rec.episode(1.0, 3, False, "no_such_state")
    with pytest.raises(ValueError, match="episode 0.*accepting"):
        rec.episode(1.0, 3, True, 0)
    with pytest.raises(ValueError, match="ret"):
        rec.episode(float("nan"), 3, False, 0)
    with pytest.raises(ValueError, match="steps"):
        rec.episode(1.0, -1, False, 0)
    with pytest.raises(ValueError, match="no episodes"):
        rec.close()
    record(tmp_path, "again")
    with pytest.raises(ValueError, match="already exists"):
        record(tmp_path, "again")
    record(tmp_path, "again", overwrite=True)
    # An exception inside the block leaves nothing behind.
    with pytest.raises(RuntimeError):
        with cadent.Recorder(tmp_path, ENV, "broken", 0) as r:
            r.episode(1.0, 3, False, 0)
            raise RuntimeError("the method failed")
    assert not (tmp_path / ENV / "broken").exists()


def test_plot_reports_an_external_method(tmp_path):
    out = tmp_path / "out"
    assert run(["run", ENV, "--method", "no_transfer", "--seeds", "2", "--episodes", "20", "--out", str(out)]) == 0
    for seed in range(2):
        record(out, "py_method", seed, n=20)
    assert run(["plot", str(out)]) == 0
    md = (out / "summary.md").read_text()
    assert "py_method (external)" in md and "**external**" in md
    s = json.loads((out / ENV / "summary.json").read_text())
    assert s["external"] == {"py_method": s["external"]["py_method"]}
    assert s["external"]["py_method"].startswith("cadent.Recorder")
    assert any(c["method"] == "py_method" and c["baseline"] == "no_transfer" for c in s["comparisons"])
    assert any(p.name.startswith("reward_per_episode") for p in (out / ENV / "figures").iterdir())
