"""reset(seed=S) and the resets after it give the scenarios of `skysep eval --seed S`: the same
per-episode measures for MVP and no-drift, through both APIs."""

import math

import pytest

import skysep
from conftest import eval_json

EPISODES = 20


def assert_same_episode(py, cli, where):
    assert set(py) == set(cli), where
    for k, v in cli.items():
        if v is None:   # not finite in JSON
            assert not math.isfinite(py[k]), (where, k)
        else:
            assert py[k] == pytest.approx(v, rel=1e-9, abs=1e-12), (where, k, py[k], v)


def parallel_episodes(policy, seed, **kwargs):
    env = skysep.parallel_env(**kwargs)
    out = []
    for k in range(EPISODES):
        env.reset(seed=seed if k == 0 else None)
        while env.agents:
            env.step(policy(env))
        out.append(env.episode_metrics())
    return out


@pytest.mark.parametrize("profile,aircraft", [("paper", 20), ("atcenv", 12)])
def test_parallel_env_scores_as_eval(profile, aircraft):
    seed = 11
    cli = eval_json("--policy", "mvp,no-drift", "--episodes", str(EPISODES), "--seed", str(seed),
                    "--profile", profile, "--aircraft", str(aircraft))
    assert [p["policy"] for p in cli["policies"]] == ["mvp", "no-drift"]
    for policy, rows in zip([skysep.policies.MVP(), skysep.policies.NoDrift()],
                            [p["per_episode"] for p in cli["policies"]]):
        py = parallel_episodes(policy, seed, profile=profile, num_aircraft=aircraft)
        assert len(rows) == EPISODES
        for k, (a, b) in enumerate(zip(py, rows)):
            assert_same_episode(a, b, (repr(policy), k))


def test_vector_env_zero_scores_as_eval_and_env_e_as_seed_plus_e():
    seed = 30
    cli = {s: eval_json("--policy", "mvp:200", "--episodes", "3", "--seed", str(s))
           for s in (seed, seed + 2)}
    venv = skysep.VectorEnv(3, num_threads=2)
    mvp = skysep.policies.MVP(lookahead_s=200)
    venv.reset(seed=seed)
    got = {0: [], 2: []}
    while len(got[0]) < 3:
        _, _, _, trunc, infos = venv.step(mvp(venv))
        if trunc.any():
            for e in (0, 2):
                got[e].append({k: infos["episode"][k][e] for k in infos["episode"]})
    for e, s in ((0, seed), (2, seed + 2)):
        rows = cli[s]["per_episode"]   # one policy: a flat object
        for k in range(3):
            assert_same_episode({k2: (int(v) if k2 in ("aircraft", "steps", "los_events") else v)
                                 for k2, v in got[e][k].items()}, rows[k], (e, k))


def test_mixed_traffic_scores_as_eval():
    cli = eval_json("--policy", "no-drift", "--episodes", "8", "--seed", "4",
                    "--set", "env.num_aircraft_min=5", "--set", "env.num_aircraft_max=9")
    py = parallel_episodes(skysep.policies.NoDrift(), 4, num_aircraft=(5, 9))[:8]
    for k, (a, b) in enumerate(zip(py, cli["per_episode"])):
        assert_same_episode(a, b, k)


@pytest.mark.parametrize("policy,name", [
    (skysep.policies.MVP(lookahead_s=120, margin=1.1), "mvp:120:1.1"),
    (skysep.policies.MVP.bluesky(), "mvp:bluesky"),
])
def test_mvp_variants_score_as_eval(policy, name):
    cli = eval_json("--policy", name, "--episodes", "6", "--seed", "9", "--aircraft", "16")
    py = parallel_episodes(policy, 9, num_aircraft=16)[:6]
    for k, (a, b) in enumerate(zip(py, cli["per_episode"])):
        assert_same_episode(a, b, (name, k))
