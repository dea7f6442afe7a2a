"""TabularVectorEnv: product states as int arrays, same-step autoreset,
agreement with the single environment, argument checks."""

import numpy as np
import pytest

import cadent


def test_shapes_dtypes_and_agreement_with_single_envs():
    n = 4
    v = cadent.TabularVectorEnv("dungeon_quest", n)
    s, q = v.reset(seed=7)
    assert s.dtype == np.int64 and q.dtype == np.int64 and s.shape == (n,)
    singles = [cadent.CadentEnv("dungeon_quest", observation="tabular") for _ in range(n)]
    for i, e in enumerate(singles):
        o, info = e.reset(seed=7 + i)
        assert (o, info["dfa_state"]) == (s[i], q[i])
    rng = np.random.default_rng(0)
    ended_any = False
    for _ in range(650):
        a = rng.integers(0, v.n_actions, n)
        st = v.step(a)
        assert st.reward.dtype == np.float64 and st.terminated.dtype == np.bool_
        for i, e in enumerate(singles):
            o, r, term, trunc, info = e.step(int(a[i]))
            assert (st.s_next[i], st.q_next[i], st.reward[i], st.terminated[i], st.truncated[i]) == (
                o, info["dfa_state"], r, term, trunc)
            if term or trunc:
                ended_any = True
                o, info = e.reset()
            assert (st.s[i], st.q[i]) == (o, info["dfa_state"]), "same-step autoreset"
    assert ended_any, "the step limit ends episodes within 650 steps (target max_steps 600)"
    assert v.accepting.dtype == np.bool_ and v.accepting.shape == (v.n_dfa_states,)


def test_bad_actions_name_the_argument():
    v = cadent.TabularVectorEnv("cadent/DungeonQuest-v0", 3)
    v.reset(seed=0)
    with pytest.raises(ValueError, match="actions: expected shape"):
        v.step(np.zeros(2, dtype=np.int64))
    with pytest.raises(ValueError, match="actions: expected an integer array"):
        v.step(np.zeros(3))
    with pytest.raises(ValueError, match="actions: sub-environment 1: invalid action 99"):
        v.step(np.array([0, 99, 0]))
    with pytest.raises(ValueError, match="num_envs"):
        cadent.TabularVectorEnv("dungeon_quest", 0)


@pytest.mark.parametrize("kwargs", [dict(instance=603), dict(split="test"), dict(instance=650, split="test")])
def test_an_instance_plays_in_every_copy_as_in_the_single_env(kwargs):
    n = 3
    v = cadent.TabularVectorEnv("dungeon_quest", n, **kwargs)
    single = cadent.CadentEnv("dungeon_quest", observation="tabular", **kwargs)
    assert v.instance == single.instance == kwargs.get("instance", 600)
    assert v.n_states == single.observation_space.n
    hand_made = cadent.TabularVectorEnv("dungeon_quest", 1)
    assert hand_made.instance is None
    s, q = v.reset(seed=3)
    singles = [cadent.CadentEnv("dungeon_quest", observation="tabular", **kwargs) for _ in range(n)]
    for i, e in enumerate(singles):
        o, info = e.reset(seed=3 + i)
        assert (o, info["dfa_state"], info["instance"]) == (s[i], q[i], v.instance)
    rng = np.random.default_rng(1)
    for _ in range(200):
        a = rng.integers(0, v.n_actions, n)
        st = v.step(a)
        for i, e in enumerate(singles):
            o, r, term, trunc, info = e.step(int(a[i]))
            assert (st.s_next[i], st.q_next[i], st.reward[i]) == (o, info["dfa_state"], r)
            if term or trunc:
                e.reset()


def test_bad_instance_arguments_name_them():
    with pytest.raises(ValueError, match=r'instance: 5 is not in split "test"'):
        cadent.TabularVectorEnv("dungeon_quest", 2, instance=5, split="test")
    with pytest.raises(ValueError, match="instance must be a non-negative integer"):
        cadent.TabularVectorEnv("dungeon_quest", 2, instance=-1)
    with pytest.raises(ValueError, match="mountain_car"):
        cadent.TabularVectorEnv("mountain_car", 2, instance=1)
