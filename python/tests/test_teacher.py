"""cadent.Teacher: the CLI's artifact as numpy arrays, refusals, the mapping."""

import json
import pathlib

import numpy as np
import pytest

import cadent

ENV = "dungeon_quest"
SMALL = {"teacher.episodes": 300}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("teacher")
    t = cadent.Teacher.train(ENV, overrides=SMALL, out=out)
    return out, t


def test_arrays_equal_the_artifact(trained):
    out, t = trained
    a = json.loads((out / ENV / "teacher.json").read_text())
    k = a["knowledge"]
    nq, na = k["n_q"], k["n_actions"]
    assert t.q.dtype == np.float64 and t.q.ndim == 3 and t.q.shape[1:] == (nq, na)
    assert np.array_equal(t.q_ad, np.array(k["q_ad"])) and t.q_ad.shape == (nq, nq)
    assert np.array_equal(t.q_ad_count, np.array(k["q_ad_count"])) and t.q_ad_count.dtype == np.int64
    for qq, p in enumerate(k["policy"]):
        if p is None:
            assert not t.pi_known[qq] and np.isnan(t.pi[qq]).all()
        else:
            assert t.pi_known[qq] and np.array_equal(t.pi[qq], p)
    assert np.array_equal(t.phi, [0.0 if p is None else p for p in k["potential"]])
    assert t.greedy_success == a["greedy_success"] and t.seed == a["seed"]
    assert len(t.curve["return"]) == len(a["curve"]) and t.curve["success"].dtype == np.bool_
    assert not t.q.flags.writeable
    # The Q-table is the bytes of teacher-q.bin (its values end the file).
    raw = (out / ENV / "teacher-q.bin").read_bytes()
    assert np.array_equal(np.frombuffer(raw[-t.q.size * 8:], dtype="<f8"), t.q.reshape(-1))
    again = cadent.Teacher.load(out, ENV, overrides=SMALL)
    assert np.array_equal(again.q, t.q)


def test_torn_and_mismatched_pairs_are_refused(trained, tmp_path):
    out, _ = trained
    with pytest.raises(ValueError, match="no teacher at"):
        cadent.Teacher.load(tmp_path, ENV)
    with pytest.raises(ValueError, match="different configuration"):
        cadent.Teacher.load(out, ENV, overrides={**SMALL, "learning.gamma": 0.98})
    torn = tmp_path / "torn" / ENV
    torn.mkdir(parents=True)
    (torn / "teacher.json").write_bytes((out / ENV / "teacher.json").read_bytes())
    q = bytearray((out / ENV / "teacher-q.bin").read_bytes())
    q[-1] ^= 1
    (torn / "teacher-q.bin").write_bytes(bytes(q))
    with pytest.raises(ValueError, match="does not belong"):
        cadent.Teacher.load(tmp_path / "torn", ENV, overrides=SMALL)
    with pytest.raises(ValueError, match="variant"):
        cadent.Teacher.train(ENV, variant="target", out=tmp_path)


def test_mapped_state_and_q_are_vectorized(trained):
    _, t = trained
    chi = t.chi
    assert chi.dtype == np.int64 and chi.min() >= 0 and chi.max() < t.q.shape[0]
    idx = np.arange(0, len(chi), 7)
    assert np.array_equal(t.mapped_state(idx), chi[idx])
    env = cadent.CadentEnv(ENV)
    obs, info = env.reset(seed=0)
    batch = np.stack([obs, obs])
    assert np.array_equal(t.mapped_state(batch), [chi[info["tabular_index"]]] * 2)
    mq = t.mapped_q(batch)
    assert mq.shape == (2,) + t.q.shape[1:]
    assert np.array_equal(t.mapped_q(batch, np.array([0, 1])), np.stack([mq[0, 0], mq[1, 1]]))
    with pytest.raises(ValueError, match="obs: target observations must have shape"):
        t.mapped_state(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="obs: expected float"):
        t.mapped_state(np.array(["a"]))
    with pytest.raises(ValueError, match="dfa_state"):
        t.mapped_q(batch, np.array([0]))
