"""`skysep.VectorEnv`: many airspaces stepped in one C++ call, EnvPool-style."""

import numpy as np

from . import _config, _core, spaces
from .parallel import _seed_value


class VectorEnv:
    """`num_envs` independent airspaces of M aircraft slots each, stepped together.

    Arrays are (num_envs, M, ...): observations (num_envs, M, obs_dim) float32 (the token views:
    row j is aircraft j's token, so agent i's transformer input is row i as the query and the
    rows of `infos["active"]` as keys), rewards (num_envs, M) float32, terminations and
    truncations (num_envs, M) bool. With mixed traffic, slots beyond a scenario's aircraft are
    zero and inactive (`infos["active"]`).

    Auto-reset, in the same step (Gymnasium 0.29's and Stable-Baselines3's convention): when an
    env's episode ends, `step` returns truncations True for its aircraft, then resets it at
    once, so the observation returned for it is the first of its next scenario; the last
    observation of the finished episode is `infos["final_observation"][e]` and its measures
    `infos["episode"][key][e]`, where `infos["_final_observation"][e]` is True.

    Env e draws its scenarios from the stream seed + e: `reset(seed=S)` makes env 0's scenarios
    those of `skysep eval --seed S`. Steps run in C++ on `num_threads` threads. Not thread-safe.
    """

    def __init__(self, num_envs, profile="paper", num_aircraft=20, observation="rel-fnn",
                 max_cycles=None, num_threads=1, set=None):
        _config.check_observation(observation)
        self._core = _core.Engine(_config.overrides(profile, num_aircraft, max_cycles, set),
                                  observation, int(num_envs), int(num_threads))
        self.num_envs = self._core.num_envs
        self.max_aircraft = self._core.max_aircraft
        self.observation_name = observation
        self.profile = profile
        self.max_cycles = self._core.episode_steps
        m, w = self.max_aircraft, self._core.obs_width
        self.single_observation_space = spaces.box(-np.inf, np.inf, (w,), np.float32)
        self.single_action_space = spaces.box(-1.0, 1.0, (2,), np.float64)
        self.observation_space = spaces.box(-np.inf, np.inf, (self.num_envs, m, w), np.float32)
        self.action_space = spaces.box(-1.0, 1.0, (self.num_envs, m, 2), np.float64)
        self._keys = ["aircraft", "steps"] + list(_core.measure_keys()) + ["los_events", "min_separation_m"]

    def reset(self, seed=None, options=None):
        """Next scenario of every env (with `seed`: env e's stream restarts at seed + e).
        Returns (observations, infos) with infos["active"]."""
        if seed is not None:
            self._core.seed(_seed_value(seed))
        self._core.reset_all()
        return self._core.observations(), {"active": self._core.active()}

    def step(self, actions):
        """actions: (num_envs, M, 2); float64 C-ordered arrays are read in place."""
        obs, rewards, intrusion, nearest, drift, done = self._core.step(np.asarray(actions))
        active = self._core.active()
        truncations = active & done[:, None]
        terminations = np.zeros_like(truncations)
        infos = {"intrusion": intrusion, "nearest_m": nearest, "drift_deg": drift}
        if done.any():
            episode = {k: np.full(self.num_envs, np.nan) for k in self._keys}
            for e in np.flatnonzero(done):
                for k, v in self._core.episode_metrics(int(e)).items():
                    episode[k][e] = v
            final_obs = obs.copy()
            final_obs[~done] = 0.0
            self._core.reset_envs(done, obs)     # the finished envs' next scenarios, in place
            infos.update({"final_observation": final_obs, "_final_observation": done.copy(),
                          "final_active": active, "episode": episode, "_episode": done.copy()})
            active = self._core.active()
        infos["active"] = active
        return obs, rewards, terminations, truncations, infos

    def record_trajectories(self, on=True):
        """Keep every env's scenes of its current episode, so that render() draws the paths
        (a copy of each scene per step; off by default)."""
        self._core.set_record_trajectories(bool(on))

    def close(self):
        pass

    @property
    def num_threads(self):
        return self._core.num_threads

    @property
    def feature_names(self):
        return self._core.feature_names

    def scene(self, env):
        """Env `env`'s current scene in SI units (see SkysepParallelEnv.scene)."""
        return self._core.scene(int(env))

    def render(self, env=0, size=600):
        """Env `env`'s current scene as an (size, size, 3) uint8 picture (with its paths so far
        after `record_trajectories(True)`)."""
        return self._core.render_rgb(int(env), int(size), f"env {env}, step {self._core.step_index(int(env))}")

    def _actions_from(self, batch):
        return batch
