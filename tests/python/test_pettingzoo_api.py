"""PettingZoo's own API and seed tests, when pettingzoo and gymnasium are importable. They are
not Debian packages: ctest runs this file against ../shared/thirdparty's copies
(with_thirdparty.sh, never skipped there) and skips it plainly where that folder is absent."""

import warnings

import pytest

pettingzoo_test = pytest.importorskip("pettingzoo.test")
gymnasium = pytest.importorskip("gymnasium")

import skysep  # noqa: E402

OBSERVATIONS = ["rel-fnn", "abs-fnn", "rel-transformer", "abs-transformer"]


@pytest.mark.parametrize("observation", OBSERVATIONS)
@pytest.mark.parametrize("profile", ["paper", "atcenv"])
def test_pettingzoo_parallel_api_and_seed_tests(observation, profile):
    def make():
        return skysep.parallel_env(observation=observation, profile=profile, num_aircraft=8, max_cycles=30)
    env = make()
    assert skysep.HAVE_GYMNASIUM and skysep.HAVE_PETTINGZOO
    assert isinstance(env.observation_space("aircraft_0"), (gymnasium.spaces.Box, gymnasium.spaces.Dict))
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # no API warning either
        pettingzoo_test.parallel_api_test(env, num_cycles=100)
    pettingzoo_test.parallel_seed_test(make)
