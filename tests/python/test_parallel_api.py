"""The PettingZoo Parallel API's semantics, as pettingzoo.test.parallel_api_test checks them
(written here: PettingZoo is not a Debian package), for every observation."""

import math
import warnings

import numpy as np
import pytest

import skysep

OBSERVATIONS = ["rel-fnn", "abs-fnn", "rel-transformer", "abs-transformer", "rel-gru"]


def sample_actions(env, rng):
    return {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}


@pytest.mark.parametrize("observation", OBSERVATIONS)
@pytest.mark.parametrize("profile", ["paper", "atcenv"])
def test_parallel_api(observation, profile):
    env = skysep.parallel_env(observation=observation, profile=profile, num_aircraft=6, max_cycles=12)
    assert env.possible_agents == [f"aircraft_{i}" for i in range(6)]
    assert env.agents == []
    assert "rgb_array" in env.metadata["render_modes"]
    # Spaces are stable objects, the same for every call.
    for a in env.possible_agents:
        assert env.observation_space(a) is env.observation_space(a)
        assert env.action_space(a) is env.action_space(a)
    assert env.action_space("aircraft_0").shape == (2,)
    assert env.unwrapped is env
    assert env.observation_spaces["aircraft_1"] is env.observation_space("aircraft_1")
    env.reset(seed=0, options={"options": 1})   # reset takes seed and options
    obs, infos = env.reset(seed=3)
    assert set(obs) == set(env.agents) == set(env.possible_agents) == set(infos)
    assert env.num_agents == 6 and env.max_num_agents == 6
    for a, o in obs.items():
        assert env.observation_space(a).contains(o), (a, o)
    rng = np.random.default_rng(0)
    steps = 0
    while env.agents:
        live = list(env.agents)
        obs, rew, term, trunc, infos = env.step(sample_actions(env, rng))
        steps += 1
        for d in (rew, term, trunc, infos):
            assert set(d) == set(live)
        assert all(isinstance(r, float) and np.isfinite(r) for r in rew.values())
        assert all(v is False for v in term.values())
        assert all(isinstance(v, bool) for v in trunc.values())
        for a in live:
            assert set(infos[a]) == {"intrusion", "nearest_m", "drift_deg"}
            assert infos[a]["nearest_m"] > 0
            assert -180 <= infos[a]["drift_deg"] <= 180
        done = [a for a in live if term[a] or trunc[a]]
        assert all(a not in env.agents for a in done)   # the done leave `agents`
        assert set(obs) == set(env.agents) or not env.agents
        for a, o in obs.items():
            assert env.observation_space(a).contains(o)
    assert steps == 12
    assert all(trunc.values())
    with pytest.raises(skysep.Error, match="call reset"):
        env.step({})
    env.close()


@pytest.mark.parametrize("observation", OBSERVATIONS)
def test_reset_with_a_seed_is_reproducible(observation):
    def rollout(seed, resets=2):
        env = skysep.parallel_env(observation=observation, num_aircraft=5, max_cycles=8)
        rng = np.random.default_rng(42)
        trace = []
        for k in range(resets):
            obs, _ = env.reset(seed=seed if k == 0 else None)
            trace.append(obs)
            while env.agents:
                obs, rew, _, _, _ = env.step(sample_actions(env, rng))
                trace.append((obs, rew))
        return trace

    def flat(trace):
        out = []
        for item in trace:
            for part in (item if isinstance(item, tuple) else (item,)):
                for k in sorted(part):
                    v = part[k]
                    if isinstance(v, dict):
                        out += [np.asarray(v["tokens"]).ravel(), np.asarray(v["mask"]).ravel()]
                    else:
                        out.append(np.asarray(v, dtype=np.float64).ravel())
        return np.concatenate(out)

    a, b, c = flat(rollout(7)), flat(rollout(7)), flat(rollout(8))
    assert np.array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_seeding_restarts_the_stream_and_unseeded_resets_continue_it():
    env = skysep.parallel_env(num_aircraft=4)
    first, _ = env.reset(seed=5)
    second, _ = env.reset()
    again, _ = env.reset(seed=5)
    assert all(np.array_equal(first[a], again[a]) for a in first)
    assert not all(np.array_equal(first[a], second[a]) for a in first)


def test_mixed_traffic_agents_vary_within_the_range():
    env = skysep.parallel_env(num_aircraft=(3, 7), max_cycles=2, observation="rel-transformer")
    assert env.possible_agents == [f"aircraft_{i}" for i in range(7)]
    counts = set()
    for k in range(30):
        obs, _ = env.reset(seed=11 if k == 0 else None)
        n = len(env.agents)
        counts.add(n)
        assert env.agents == env.possible_agents[:n]
        for i, a in enumerate(env.agents):
            o = obs[a]
            assert env.observation_space(a).contains(o)
            assert o["mask"].sum() == n
            assert not o["tokens"][n:].any()   # padding rows are zero
    assert min(counts) >= 3 and max(counts) <= 7 and len(counts) >= 3


def test_transformer_observation_puts_the_agent_first():
    env = skysep.parallel_env(num_aircraft=5, observation="abs-transformer")
    obs, _ = env.reset(seed=2)
    scene_tokens = env._core.observations()[0]
    for i, a in enumerate(env.agents):
        t = obs[a]["tokens"]
        assert np.array_equal(t[0], scene_tokens[i])
        others = [j for j in range(5) if j != i]
        assert np.array_equal(t[1:], scene_tokens[others])


@pytest.mark.parametrize("observation", ["abs-transformer", "rel-transformer"])
def test_token_observation_is_the_normalised_scene(observation):
    # Undoing the token scaling gives (x, y, vx, vy, v, sin drift, cos drift) of the scene.
    env = skysep.parallel_env(num_aircraft=6, observation=observation)
    env.reset(seed=4)
    env.step({a: np.array([0.3, -0.2]) for a in env.agents})
    mean, std = env._core.normalization()
    raw = env._core.observations()[0] * std + mean
    s = env.scene()
    vx, vy = s["speed_mps"] * np.sin(s["track_rad"]), s["speed_mps"] * np.cos(s["track_rad"])
    bearing = np.arctan2(s["target_x_m"] - s["x_m"], s["target_y_m"] - s["y_m"])
    drift = bearing - s["track_rad"]
    expect = np.stack([s["x_m"], s["y_m"], vx, vy, s["speed_mps"], np.sin(drift), np.cos(drift)], 1)
    np.testing.assert_allclose(raw[:, :7], expect, rtol=1e-5, atol=1e-2)
    if observation == "rel-transformer":
        np.testing.assert_allclose(raw[:, 7], s["track_rad"], rtol=1e-6)  # the track, raw


def test_fnn_observation_is_the_normalised_view():
    # rel-fnn (paper, Table II): column 0 is the own speed, m/s.
    env = skysep.parallel_env(num_aircraft=6, observation="rel-fnn")
    obs, _ = env.reset(seed=4)
    mean, std = env._core.normalization()
    assert env.feature_names[0] == "v"
    speed = np.array([obs[a][0] for a in env.agents]) * std[0] + mean[0]
    np.testing.assert_allclose(speed, env.scene()["speed_mps"], rtol=1e-5)


def test_render():
    env = skysep.parallel_env(num_aircraft=4, render_mode="rgb_array", render_size=200)
    env.reset(seed=1)
    img = env.render()
    assert img.shape == (200, 200, 3) and img.dtype == np.uint8
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 5   # aircraft, airspace, background
    # After some steps the picture also holds the paths flown so far.
    for _ in range(20):
        env.step({a: np.array([0.5, 0.0]) for a in env.agents})
    with_paths = env.render()
    assert env._core.step_index(0) == 20
    still = skysep.parallel_env(num_aircraft=4, render_size=200)
    still.reset(seed=1)
    for _ in range(20):
        still.step({a: np.array([0.5, 0.0]) for a in still.agents})
    no_paths = still._core.render_rgb(0, 200, "step 20")
    assert (with_paths != no_paths).any()
    # A new episode starts without paths: the same picture as a fresh env's of that scenario.
    env.reset()
    fresh = skysep.parallel_env(num_aircraft=4, render_mode="rgb_array", render_size=200)
    fresh.reset(seed=1)
    fresh.reset()
    assert np.array_equal(env.render(), fresh.render())
    quiet = skysep.parallel_env(num_aircraft=4)
    quiet.reset(seed=1)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert quiet.render() is None
    assert any("render_mode" in str(x.message) for x in w)


def test_spaces_without_gymnasium_behave_like_gymnasiums():
    from skysep import spaces
    box = spaces.StandInBox(-1.0, 1.0, (2,), np.float32)
    box.seed(3)
    x = box.sample()
    assert x.shape == (2,) and x.dtype == np.float32 and box.contains(x)
    assert not box.contains(np.array([2.0, 0.0], dtype=np.float32))
    assert not box.contains(np.zeros(3, dtype=np.float32))
    box.seed(3)
    assert np.array_equal(box.sample(), x)
    d = spaces.StandInDict({"tokens": spaces.StandInBox(-np.inf, np.inf, (3, 2)),
                            "mask": spaces.StandInBox(0, 1, (3,), np.int8)})
    s = d.sample()
    assert d.contains(s) and s["mask"].dtype == np.int8
    assert not d.contains({"tokens": s["tokens"]})
    assert skysep.HAVE_GYMNASIUM == (type(skysep.parallel_env().action_space("aircraft_0")).__module__
                                     .startswith("gymnasium"))


def test_reset_to_a_scene_starts_there():
    """reset(options={"scene": S}) starts the episode from S (a state read from BlueSky, say):
    the same observations as the env's own scenario, fewer aircraft than num_aircraft allowed;
    a malformed scene is refused naming the key."""
    env = skysep.parallel_env(num_aircraft=10)
    obs, _ = env.reset(seed=3)
    scene = env.scene()
    other = skysep.parallel_env(num_aircraft=12)
    again, _ = other.reset(options={"scene": scene})
    assert list(again) == env.agents
    assert all(np.array_equal(obs[a], again[a]) for a in obs)
    assert other.scene()["x_m"].tolist() == scene["x_m"].tolist()
    with pytest.raises(skysep.Error, match=r"scene\['y_m'\] has 1 dimension\(s\) and 3 values"):
        other.reset(options={"scene": dict(scene, y_m=scene["y_m"][:3])})
    with pytest.raises(skysep.Error, match="no 'target_x_m'"):
        other.reset(options={"scene": {k: v for k, v in scene.items() if k != "target_x_m"}})
    with pytest.raises(skysep.Error, match="unknown key 'z_m'"):
        other.reset(options={"scene": dict(scene, z_m=scene["x_m"])})
    small = skysep.parallel_env(num_aircraft=4)
    with pytest.raises(skysep.Error, match="a scenario of 10 aircraft: this env takes 1 to 4"):
        small.reset(options={"scene": scene})
    assert other.action_limits["max_heading_change_rad"] == pytest.approx(math.radians(25))
