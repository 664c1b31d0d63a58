"""Shared fixtures: the skysep package (PYTHONPATH=build/python, set by ctest) and the binary."""

import json
import os
import subprocess

import pytest

import skysep  # noqa: F401  (fails early with the import error when the package is not built)


def skysep_binary():
    path = os.environ.get("SKYSEP_BINARY")
    if not path:
        here = os.path.dirname(os.path.abspath(__file__))
        path = os.path.join(here, "..", "..", "build", "skysep")
    return path


def run_skysep(*args, check=True):
    """Runs the skysep binary; returns (exit code, stdout, stderr)."""
    r = subprocess.run([skysep_binary(), *args], capture_output=True, text=True, timeout=600)
    if check and r.returncode != 0:
        raise AssertionError(f"skysep {' '.join(args)} exited {r.returncode}:\n{r.stdout}\n{r.stderr}")
    return r.returncode, r.stdout, r.stderr


def eval_json(*args):
    """`skysep eval ... --json --per-episode` parsed."""
    _, out, _ = run_skysep("eval", *args, "--json", "--per-episode", "--log-level", "warn")
    return json.loads(out)


@pytest.fixture(scope="session")
def trained(tmp_path_factory):
    """Small checkpoints trained by `skysep train` (4 aircraft, 10-step episodes): a function
    architecture -> run directory, each trained once per session."""
    out = tmp_path_factory.mktemp("runs")
    made = {}

    def get(architecture, profile="paper", networks="clean"):
        key = (architecture, profile, networks)
        if key not in made:
            run_id = f"{architecture}-{profile}-{networks}"
            run_skysep("train", "--transport", "inproc", "--architecture", architecture,
                       "--run-id", run_id, "--episodes", "3", "--set", f"env.profile={profile}", "--set", f"learner.networks={networks}",
                       "--set", f"run.out_dir={out}", "--set", "env.num_aircraft=4",
                       "--set", "env.episode_steps=10", "--set", "actor.num_envs=2",
                       "--set", "learner.batch_mode=agent_rows", "--set", "learner.batch_size=32",
                       "--set", "learner.hidden=16",
                       "--set", f"learner.algorithm={'sac_value' if networks == 'atcenv' else 'sac_twin_q'}", "--set", "learner.update_every_env_steps=4",
                       "--set", "replay.min_size_transitions=64", "--log-level", "warn")
            made[key] = str(out / run_id)
        return made[key]

    return get
