"""Reference policies and trained checkpoints from Python."""

import os
import shutil

import numpy as np
import pytest

import skysep
from conftest import eval_json
from test_eval_match import assert_same_episode


@pytest.mark.parametrize("architecture", ["rel-fnn", "rel-transformer", "abs-fnn", "abs-transformer", "rel-gru"])
def test_load_policy_scores_as_eval_deterministic(trained, architecture):
    run = trained(architecture)
    policy = skysep.load_policy(run, deterministic=True)
    assert policy.observation == architecture
    assert policy.info["episodes"] >= 3 and policy.info["networks"] == "clean"
    cli = eval_json("--policy", f"checkpoint:{run}", "--deterministic", "--episodes", "6",
                    "--seed", "13")
    env = skysep.parallel_env(observation=architecture, num_aircraft=4, max_cycles=10)
    for k, row in enumerate(cli["per_episode"]):
        env.reset(seed=13 if k == 0 else None)
        while env.agents:
            env.step(policy(env))
        assert_same_episode(env.episode_metrics(), row, (architecture, k))


@pytest.mark.parametrize("architecture", ["rel-transformer", "abs-transformer"])
def test_published_network_set_on_its_profile_scores_as_eval(trained, architecture):
    run = trained(architecture, profile="atcenv", networks="atcenv")
    policy = skysep.load_policy(run)
    assert (policy.info["networks"], policy.info["algorithm"], policy.info["profile"]) == \
        ("atcenv", "sac_value", "atcenv")
    cli = eval_json("--policy", f"checkpoint:{run}", "--deterministic", "--episodes", "4", "--seed", "3")
    env = skysep.parallel_env(observation=architecture, profile="atcenv", num_aircraft=4, max_cycles=10)
    for k, row in enumerate(cli["per_episode"]):
        env.reset(seed=3 if k == 0 else None)
        while env.agents:
            env.step(policy(env))
        assert_same_episode(env.episode_metrics(), row, (architecture, k))


def test_trained_policy_batches_over_a_vector_env(trained):
    policy = skysep.load_policy(trained("rel-fnn"))
    venv = skysep.VectorEnv(3, num_aircraft=4, observation="rel-fnn")
    venv.reset(seed=2)
    batched = policy(venv)
    assert batched.shape == (3, 4, 2) and np.all(np.abs(batched) <= 1)
    for e in range(3):
        env = skysep.parallel_env(num_aircraft=4, observation="rel-fnn")
        env.reset(seed=2 + e)
        one = policy(env)
        np.testing.assert_allclose(np.stack([one[a] for a in env.agents]), batched[e], atol=1e-6)


def test_the_actor_alone_acts_as_the_full_checkpoint(trained):
    run = trained("rel-transformer")
    full = skysep.load_policy(os.path.join(run, "checkpoint.skyckpt"))
    alone = skysep.load_policy(os.path.join(run, "actor.skyckpt"))
    assert os.path.getsize(os.path.join(run, "actor.skyckpt")) < os.path.getsize(os.path.join(run, "checkpoint.skyckpt"))
    assert alone.info["episodes"] == full.info["episodes"]
    venv = skysep.VectorEnv(3, num_aircraft=4, observation="rel-transformer")
    venv.reset(seed=5)
    np.testing.assert_array_equal(full(venv), alone(venv))


def test_stochastic_policy_samples_reproducibly(trained):
    run = trained("rel-fnn")
    env = skysep.parallel_env(num_aircraft=4)
    env.reset(seed=1)
    a = skysep.load_policy(run, deterministic=False, seed=5)(env)
    b = skysep.load_policy(run, deterministic=False, seed=5)(env)
    d = skysep.load_policy(run, deterministic=True)(env)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not all(np.array_equal(a[k], d[k]) for k in a)


def test_a_checkpoint_of_another_observation_or_profile_is_refused(trained):
    policy = skysep.load_policy(trained("rel-fnn"))
    env = skysep.parallel_env(observation="abs-transformer", num_aircraft=4)
    env.reset(seed=0)
    with pytest.raises(skysep.Error, match=r"trained on the rel-fnn observation.*abs-transformer"):
        policy(env)
    atcenv = skysep.parallel_env(observation="rel-fnn", profile="atcenv", num_aircraft=4)
    atcenv.reset(seed=0)
    with pytest.raises(skysep.Error, match=r"paper profile.*atcenv"):
        policy(atcenv)


def test_damaged_and_missing_checkpoints_raise(trained, tmp_path):
    src = os.path.join(trained("rel-fnn"), "checkpoint.skyckpt")
    bad = tmp_path / "bad.skyckpt"
    data = bytearray(open(src, "rb").read())
    data[len(data) // 2] ^= 0xFF
    bad.write_bytes(bytes(data))
    with pytest.raises(skysep.CorruptError):
        skysep.load_policy(str(bad))
    short = tmp_path / "short.skyckpt"
    short.write_bytes(bytes(data[:100]))
    with pytest.raises(skysep.CorruptError):
        skysep.load_policy(str(short))
    with pytest.raises(FileNotFoundError):
        skysep.load_policy(str(tmp_path / "nothing-here"))
    copy = tmp_path / "run"
    shutil.copytree(trained("rel-fnn"), copy)
    assert skysep.load_policy(str(copy)).info["architecture"] == "rel-fnn"
    assert skysep.load_policy(copy / "checkpoint.skyckpt").info["architecture"] == "rel-fnn"


def test_a_shielded_policy_scores_as_eval_and_reports_its_overrides(trained):
    run = trained("rel-fnn")
    shield = skysep.policies.Shield(skysep.load_policy(run), horizon_s=3600)
    assert repr(shield).startswith("Shield(TrainedPolicy(") and shield.override_share == 0
    cli = eval_json("--policy", f"shield:checkpoint:{run}:3600", "--deterministic", "--episodes",
                    "6", "--seed", "13")
    env = skysep.parallel_env(observation="rel-fnn", num_aircraft=4, max_cycles=10)
    for k, row in enumerate(cli["per_episode"]):
        env.reset(seed=13 if k == 0 else None)
        while env.agents:
            env.step(shield(env))
        assert_same_episode(env.episode_metrics(), row, ("shield", k))
    assert 0 < shield.override_share <= 1
    assert shield.override_share == pytest.approx(cli["shield_override_share"], abs=1e-9)
    with pytest.raises(skysep.Error, match="horizon_s = 0"):
        skysep.policies.Shield(skysep.policies.NoDrift(), horizon_s=0)
    with pytest.raises(skysep.Error, match="mvp = 'mvp:bluesky'"):
        skysep.policies.Shield(skysep.policies.NoDrift(), mvp="mvp:bluesky")
    with pytest.raises(skysep.Error, match="must be a skysep policy"):
        skysep.policies.Shield(lambda env: None)


def test_reference_policies():
    env = skysep.parallel_env(num_aircraft=5)
    env.reset(seed=3)
    nd = skysep.policies.NoDrift()(env)
    assert set(nd) == set(env.agents) and all(v.shape == (2,) and v.dtype == np.float64 for v in nd.values())
    r1 = skysep.policies.Random(seed=4)(env)
    r2 = skysep.policies.Random(seed=4)(env)
    assert all(np.array_equal(r1[a], r2[a]) for a in r1)
    assert all(np.all(np.abs(v) <= 1) for v in r1.values())
    mvp = skysep.policies.MVP(lookahead_s=120)
    assert repr(mvp) == "MVP(lookahead_s=120)"
    assert repr(skysep.policies.MVP(margin=1.2)) == "MVP(lookahead_s=300, margin=1.2)"
    assert repr(skysep.policies.MVP.bluesky()) == "MVP.bluesky()"
    venv = skysep.VectorEnv(2, num_aircraft=5)
    venv.reset(seed=3)
    batch = mvp(venv)
    assert batch.shape == (2, 5, 2) and batch.dtype == np.float64
    # A policy follows the env it is called on.
    assert set(mvp(env)) == set(env.agents)


def test_mvp_begins_each_episode():
    # Two MVP instances, one of which has seen another episode first, act the same.
    env = skysep.parallel_env(num_aircraft=20, max_cycles=20)
    used = skysep.policies.MVP()
    env.reset(seed=1)
    while env.agents:
        env.step(used(env))
    env.reset(seed=2)
    fresh = skysep.policies.MVP()
    while env.agents:
        a, b = used(env), fresh(env)
        assert all(np.array_equal(a[k], b[k]) for k in a)
        env.step(a)
