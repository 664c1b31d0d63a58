"""Every error path is a Python exception with skysep's message; nothing crashes the
interpreter, and nothing clamps a NaN silently."""

import numpy as np
import pytest

import skysep


@pytest.mark.parametrize("kwargs,message", [
    (dict(profile="bluesky"), r"profile = 'bluesky': must be one of paper, atcenv"),
    (dict(observation="cnn"), r"observation = 'cnn': must be one of"),
    (dict(num_aircraft=0), r"env.num_aircraft = 0"),
    (dict(num_aircraft=2000), r"env.num_aircraft = 2000"),
    (dict(num_aircraft=(5,)), r"num_aircraft = \(5,\)"),
    (dict(num_aircraft=(9, 3)), r"env.num_aircraft_max = 3"),
    (dict(num_aircraft="20"), r"num_aircraft = '20'"),
    (dict(max_cycles=0), r"env.episode_steps = 0"),
    (dict(max_cycles=2.5), r"max_cycles = 2.5"),
    (dict(render_mode="human"), r"render_mode = 'human'"),
    (dict(set={"env.no_such_field": 1}), r"no_such_field"),
    (dict(set={"learner.hidden": 8}), r"'learner.hidden': the environment reads only env"),
    (dict(set={"env.separation_m": "far"}), r"separation_m"),
    (dict(set={"env.separation_m": float("nan")}), r"separation_m"),
    (dict(set={"env.separation_m": [1]}), r"must be a bool, a number or a string"),
])
def test_bad_kwargs(kwargs, message):
    with pytest.raises(skysep.Error, match=message):
        skysep.parallel_env(**kwargs)
    if "render_mode" not in kwargs:
        with pytest.raises(skysep.Error, match=message):
            skysep.VectorEnv(2, **kwargs)


def test_errors_are_value_errors():
    assert issubclass(skysep.Error, ValueError) and issubclass(skysep.CorruptError, skysep.Error)


@pytest.mark.parametrize("num_envs,threads,message", [(0, 1, r"num_envs = 0"), (2, 0, r"num_threads = 0"),
                                                      (70000, 1, r"num_envs = 70000")])
def test_bad_vector_sizes(num_envs, threads, message):
    with pytest.raises(skysep.Error, match=message):
        skysep.VectorEnv(num_envs, num_threads=threads)


def test_bad_parallel_actions_change_nothing():
    env = skysep.parallel_env(num_aircraft=3, max_cycles=4)
    with pytest.raises(skysep.Error, match="call reset"):
        env.step({})
    obs, _ = env.reset(seed=1)
    good = {a: np.zeros(2) for a in env.agents}
    cases = [
        ({**good, "aircraft_0": np.array([np.nan, 0.0])}, r"aircraft_0 \(env 0\) = \(nan, 0\).*finite"),
        ({**good, "aircraft_1": np.array([0.0, np.inf])}, r"aircraft_1.*inf"),
        ({**good, "aircraft_2": np.zeros(3)}, r"actions\['aircraft_2'\] has shape \(3,\): must be \(2,\)"),
        ({**good, "aircraft_9": np.zeros(2)}, r"'aircraft_9' is not an agent"),
        ({"aircraft_0": np.zeros(2)}, r"no action for aircraft_1, aircraft_2"),
    ]
    for actions, message in cases:
        with pytest.raises(skysep.Error, match=message):
            env.step(actions)
    assert env._core.step_index(0) == 0          # nothing was stepped
    obs2, *_ = env.step(good)
    ref = skysep.parallel_env(num_aircraft=3, max_cycles=4)
    ref.reset(seed=1)
    obs3, *_ = ref.step(good)
    assert all(np.array_equal(obs2[a], obs3[a]) for a in obs2)
    with pytest.raises(skysep.Error, match="not one of aircraft_0"):
        env.observation_space("pilot")
    with pytest.raises(skysep.Error, match=r"the episode is not over \(1 of 4 steps\)"):
        env.episode_metrics()
    with pytest.raises(skysep.Error, match="seed = -1"):
        env.reset(seed=-1)


def test_bad_vector_actions():
    venv = skysep.VectorEnv(2, num_aircraft=3, max_cycles=2)
    with pytest.raises(skysep.Error, match="call reset"):
        venv.step(np.zeros((2, 3, 2)))
    venv.reset(seed=0)
    with pytest.raises(skysep.Error, match=r"actions of shape \(3, 2\): must be \(num_envs, max_aircraft, 2\) = \(2, 3, 2\)"):
        venv.step(np.zeros((3, 2)))
    with pytest.raises(skysep.Error, match=r"actions of shape \(2, 3, 3\)"):
        venv.step(np.zeros((2, 3, 3)))
    with pytest.raises(skysep.Error, match=r"dtype.*must be numbers"):
        venv.step(np.full((2, 3, 2), "x"))
    a = np.zeros((2, 3, 2))
    a[1, 2, 1] = np.nan
    with pytest.raises(skysep.Error, match=r"aircraft_2 \(env 1\)"):
        venv.step(a)
    assert venv._core.step_index(0) == 0 and venv._core.step_index(1) == 0
    with pytest.raises(skysep.Error, match=r"env index 5"):
        venv.scene(5)


def test_out_of_range_actions_are_clipped_as_in_training():
    a, b = skysep.parallel_env(num_aircraft=3), skysep.parallel_env(num_aircraft=3)
    a.reset(seed=2)
    b.reset(seed=2)
    oa, *_ = a.step({k: np.array([7.0, -3.0]) for k in a.agents})
    ob, *_ = b.step({k: np.array([1.0, -1.0]) for k in b.agents})
    assert all(np.array_equal(oa[k], ob[k]) for k in oa)


def test_policies_refuse_what_they_cannot_act_on():
    with pytest.raises(skysep.Error, match=r"look-ahead must be a number of seconds"):
        skysep.policies.MVP(lookahead_s=-5)
    with pytest.raises(skysep.Error, match=r"margin must be a number in \[1, 3\]"):
        skysep.policies.MVP(margin=0.5)
    with pytest.raises(skysep.Error, match=r"seed = -1"):
        skysep.policies.Random(seed=-1)
    with pytest.raises(skysep.Error, match="acts on a skysep.parallel_env"):
        skysep.policies.NoDrift()(object())
    with pytest.raises(skysep.Error, match="call reset"):
        skysep.policies.MVP()(skysep.parallel_env())
    with pytest.raises(skysep.Error, match="call reset"):
        skysep.policies.NoDrift()(skysep.VectorEnv(2))
