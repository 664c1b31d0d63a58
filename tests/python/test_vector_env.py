"""VectorEnv: shapes, the same-step auto-reset, threads, and agreement with parallel_env."""

import numpy as np
import pytest

import skysep


@pytest.mark.parametrize("observation,width", [("rel-fnn", 18), ("abs-fnn", 19),
                                               ("rel-transformer", 8), ("abs-transformer", 7)])
def test_shapes(observation, width):
    venv = skysep.VectorEnv(5, num_aircraft=7, observation=observation, max_cycles=3)
    obs, infos = venv.reset(seed=0)
    assert obs.shape == (5, 7, width) and obs.dtype == np.float32
    assert infos["active"].shape == (5, 7) and infos["active"].all()
    assert venv.single_observation_space.shape == (width,)
    assert venv.action_space.shape == (5, 7, 2)
    obs, rew, term, trunc, infos = venv.step(np.zeros((5, 7, 2)))
    assert rew.shape == (5, 7) and rew.dtype == np.float32
    assert term.shape == trunc.shape == (5, 7) and term.dtype == bool
    for k in ("intrusion", "nearest_m", "drift_deg", "active"):
        assert infos[k].shape == (5, 7), k


def test_auto_reset_in_the_same_step():
    venv = skysep.VectorEnv(4, num_aircraft=5, max_cycles=3)
    venv.reset(seed=9)
    ref = skysep.VectorEnv(4, num_aircraft=5, max_cycles=3)   # stepped without auto-reset
    ref.reset(seed=9)
    actions = np.full((4, 5, 2), 0.2)
    for t in range(3):
        obs, _, term, trunc, infos = venv.step(actions)
        ref._core.step(actions)
        if t < 2:
            assert not trunc.any() and "final_observation" not in infos
    assert trunc.all() and not term.any()
    assert infos["_final_observation"].all() and infos["_episode"].all()
    final = ref._core.observations()
    np.testing.assert_array_equal(infos["final_observation"], final)
    ref._core.reset_all()
    np.testing.assert_array_equal(obs, ref._core.observations())   # the next scenario's first
    assert not np.array_equal(obs, final)
    assert set(infos["episode"]) >= {"reward", "intrusions", "drift_deg", "los_per_aircraft_hour"}
    assert np.isfinite(infos["episode"]["reward"]).all()
    assert (infos["episode"]["steps"] == 3).all()
    obs, _, _, trunc, _ = venv.step(actions)                       # the new episode runs on
    assert not trunc.any()


def test_threads_give_the_same_run():
    def run(threads):
        venv = skysep.VectorEnv(6, num_threads=threads, max_cycles=5)
        obs, _ = venv.reset(seed=3)
        mvp = skysep.policies.MVP()
        trace = [obs]
        for _ in range(12):
            obs, rew, _, _, _ = venv.step(mvp(venv))
            trace += [obs, rew]
        return trace
    a, b = run(1), run(2)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert skysep.VectorEnv(2, num_threads=2).num_threads == 2


def test_env_zero_is_the_parallel_env_with_the_same_seed():
    venv = skysep.VectorEnv(2, num_aircraft=6, observation="rel-fnn")
    penv = skysep.parallel_env(num_aircraft=6, observation="rel-fnn")
    vobs, _ = venv.reset(seed=21)
    pobs, _ = penv.reset(seed=21)
    rng = np.random.default_rng(1)
    for _ in range(5):
        np.testing.assert_array_equal(vobs[0], np.stack([pobs[a] for a in penv.agents]))
        act = rng.uniform(-1, 1, (2, 6, 2))
        vobs, vrew, _, _, vinfo = venv.step(act)
        pobs, prew, _, _, pinfo = penv.step({a: act[0, i] for i, a in enumerate(penv.agents)})
        np.testing.assert_array_equal(vrew[0], [prew[a] for a in penv.agents])
        np.testing.assert_array_equal(vinfo["intrusion"][0], [pinfo[a]["intrusion"] for a in penv.agents])


def test_mixed_traffic_pads_inactive_slots():
    venv = skysep.VectorEnv(8, num_aircraft=(2, 6), max_cycles=2)
    obs, infos = venv.reset(seed=5)
    active = infos["active"]
    assert active.shape == (8, 6)
    n = active.sum(1)
    assert n.min() >= 2 and n.max() <= 6 and len(set(n)) > 1
    assert not obs[~active].any()
    _, rew, _, _, _ = venv.step(np.ones((8, 6, 2)))
    assert not rew[~active].any()


def test_actions_are_read_in_place_or_converted():
    venv = skysep.VectorEnv(2, num_aircraft=3)
    venv.reset(seed=0)
    f32 = np.full((2, 3, 2), 0.1, dtype=np.float32)
    venv.step(f32)                      # converted once
    venv.step(np.asfortranarray(np.zeros((2, 3, 2))))
    venv.step(np.zeros((2, 3, 2), dtype=np.int64))
