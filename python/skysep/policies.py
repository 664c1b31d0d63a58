"""Reference and trained policies, each callable on a `parallel_env` or a `VectorEnv`.

`policy(env)` returns actions for the env's current state in the form that env's `step` takes:
a dict of (2,) float64 arrays for a parallel env, a (num_envs, M, 2) float64 array for a
VectorEnv. Policies with memory (MVP) begin each episode by themselves. A policy follows the
last env it was called on; not thread-safe.
"""

import os

from . import _core


class _Policy:
    def __init__(self, core_policy):
        self._policy = core_policy

    def __call__(self, env):
        core = getattr(env, "_core", None)
        if not isinstance(core, _core.Engine):
            raise _core.Error(f"{type(self).__name__}: acts on a skysep.parallel_env or "
                              f"skysep.VectorEnv, not {type(env).__name__}")
        return env._actions_from(self._policy.act(core))


class MVP(_Policy):
    """The Modified Voltage Potential resolver as the authors' published code implements it
    (`skysep eval --policy mvp`): it detects conflicts within `lookahead_s` closer than 1.05 S
    and resolves them to the bare separation S. With `margin`, it detects and resolves to
    S x margin alike, as BlueSky's resolution factor (`--policy mvp:LOOKAHEAD_S:MARGIN`).
    `MVP.bluesky()` is BlueSky's own MVP (`--policy mvp:bluesky`)."""

    def __init__(self, lookahead_s=300.0, margin=None):
        self.lookahead_s = float(lookahead_s)
        self.margin = None if margin is None else float(margin)
        name = f"mvp:{self.lookahead_s!r}" + ("" if margin is None else f":{self.margin!r}")
        super().__init__(_core.ReferencePolicy(name, 0))
        self.name = name

    @classmethod
    def bluesky(cls):
        """BlueSky's own resolver (`--policy mvp:bluesky`): its state-based detection (look-ahead
        300 s), MVP resolution to 1.01 S and navigation resumed past the closest point of
        approach, acting through skysep's dynamics (docs/simulator.md, "Stronger MVPs")."""
        policy = cls.__new__(cls)
        _Policy.__init__(policy, _core.ReferencePolicy("mvp:bluesky", 0))
        policy.lookahead_s, policy.margin, policy.name = 300.0, None, "mvp:bluesky"
        return policy

    def __repr__(self):
        if self.name == "mvp:bluesky":
            return "MVP.bluesky()"
        return f"MVP(lookahead_s={self.lookahead_s:g}" + \
            ("" if self.margin is None else f", margin={self.margin:g}") + ")"


class NoDrift(_Policy):
    """Every aircraft keeps its track and speed (straight at its target)."""

    def __init__(self):
        super().__init__(_core.ReferencePolicy("no-drift", 0))

    def __repr__(self):
        return "NoDrift()"


class Random(_Policy):
    """N(0, 0.33^2) per action component (the published code's random policy); env e of a
    VectorEnv draws from the stream seed + e."""

    def __init__(self, seed=0):
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise _core.Error(f"Random(seed = {seed!r}): must be a non-negative int")
        super().__init__(_core.ReferencePolicy("random", seed))
        self.seed = seed

    def __repr__(self):
        return f"Random(seed={self.seed})"


class Shield(_Policy):
    """A safety shield around `policy` (`skysep eval --policy shield:POLICY:T`): every aircraft
    flies `policy`'s action, except those that `mvp`'s detection finds heading for a loss of
    separation within `horizon_s` seconds, which fly that MVP's resolution for the step.
    `override_share` is the share of aircraft-steps overridden so far."""

    def __init__(self, policy, horizon_s=120.0, mvp="mvp:3600:1.15"):
        if not isinstance(policy, _Policy):
            raise _core.Error(f"Shield(policy = {policy!r}): must be a skysep policy "
                              "(MVP, NoDrift, Random, load_policy(...), Shield)")
        self.policy, self.horizon_s, self.mvp = policy, float(horizon_s), str(mvp)
        super().__init__(_core.ShieldPolicy(policy._policy, self.mvp, self.horizon_s))

    @property
    def override_share(self):
        d = self._policy.decisions
        return self._policy.overridden / d if d else 0.0

    def __repr__(self):
        return f"Shield({self.policy!r}, horizon_s={self.horizon_s:g}, mvp={self.mvp!r})"


class TrainedPolicy(_Policy):
    """A checkpoint's actor, inferring in C++ with LibTorch (batched over a VectorEnv's envs).

    Acts only on envs with the observation and profile it was trained on (a mismatch raises
    skysep.Error naming both). `info` says what it is: architecture, networks, algorithm,
    profile, episodes and updates trained, the checkpoint file and its config.
    """

    def __init__(self, core_policy, run_dir):
        super().__init__(core_policy)
        self.info = _core.trained_info(core_policy)
        self.run_dir = run_dir

    @property
    def observation(self):
        """The observation an env must publish for this policy (parallel_env(observation=...))."""
        return self.info["architecture"]

    def __repr__(self):
        i = self.info
        return (f"TrainedPolicy({self.run_dir!r}: {i['architecture']}, {i['profile']} profile, "
                f"{i['episodes']} episodes, {'deterministic' if i['deterministic'] else 'stochastic'})")


def load_policy(run_dir, deterministic=True, seed=0):
    """Loads a trained checkpoint: a run directory (its checkpoint.skyckpt) or the file itself,
    of any architecture and either network set. With deterministic=False it samples, as the
    paper reports, from LibTorch's generator seeded with `seed`. Raises FileNotFoundError for a
    missing checkpoint and skysep.CorruptError for a damaged one."""
    path = os.fspath(run_dir)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _core.Error(f"load_policy(seed = {seed!r}): must be a non-negative int")
    return TrainedPolicy(_core.load_trained(path, bool(deterministic), seed), path)
