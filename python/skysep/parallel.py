"""`skysep.parallel_env`: one airspace as a PettingZoo Parallel environment."""

import numpy as np

from . import _config, _core, spaces

try:  # pragma: no cover - depends on what is installed
    from pettingzoo import ParallelEnv as _ParallelBase
except ImportError:  # pragma: no cover
    _ParallelBase = object

HAVE_PETTINGZOO = _ParallelBase is not object


class SkysepParallelEnv(_ParallelBase):
    """Aircraft agents in one airspace; every aircraft acts at every step.

    Agents are "aircraft_0" ... "aircraft_{M-1}" (M the largest aircraft count). An episode
    lasts `max_cycles` steps for every aircraft at once: at its last step every agent is
    truncated (a time limit; no aircraft terminates earlier) and leaves `agents`.
    Actions are the policy's pair in [-1, 1] (heading change, speed change; values outside are
    clipped, a non-finite value raises). Not thread-safe.
    """

    metadata = {"name": "skysep_v0", "render_modes": ["rgb_array"], "is_parallelizable": True,
                "render_fps": 10}

    def __init__(self, profile="paper", num_aircraft=20, observation="rel-fnn", max_cycles=None,
                 render_mode=None, set=None, render_size=600):
        _config.check_observation(observation)
        if render_mode not in (None, "rgb_array"):
            raise _core.Error(f"render_mode = {render_mode!r}: must be None or 'rgb_array'")
        self._core = _core.Engine(_config.overrides(profile, num_aircraft, max_cycles, set),
                                  observation, 1, 1)
        self.render_mode = render_mode
        if render_mode == "rgb_array":
            self._core.set_record_trajectories(True)   # render() draws the paths so far
        self.render_size = int(render_size)
        self.observation_name = observation
        self.profile = profile
        self.max_cycles = self._core.episode_steps
        m = self._core.max_aircraft
        self.possible_agents = [f"aircraft_{i}" for i in range(m)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents = []
        w = self._core.obs_width
        if self._core.tokens:
            self._obs_space = spaces.dict_space({
                "tokens": spaces.box(-np.inf, np.inf, (m, w), np.float32),
                "mask": spaces.box(0, 1, (m,), np.int8)})
        else:
            self._obs_space = spaces.box(-np.inf, np.inf, (w,), np.float32)
        # float64, the simulator's own precision: a policy's actions reach it unrounded.
        self._act_space = spaces.box(-1.0, 1.0, (2,), np.float64)
        self._actions = np.zeros((1, m, 2), dtype=np.float64)
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = {a: self._act_space for a in self.possible_agents}

    # -- the PettingZoo API ---------------------------------------------------------------------
    def observation_space(self, agent):
        self._check_agent(agent)
        return self._obs_space

    def action_space(self, agent):
        self._check_agent(agent)
        return self._act_space

    @property
    def unwrapped(self):
        return self

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    def reset(self, seed=None, options=None):
        """Draws the next scenario; with `seed`, first restarts the scenario stream at `seed`
        (the stream of `skysep eval --seed SEED`: the k-th reset after reset(seed=S) is
        scenario k of that set). Before any seed is given, the stream is run.seed's (1).

        With options={"scene": S} the episode starts from S instead (nothing is drawn): a dict
        with the keys of scene() (x_m, y_m, track_rad, speed_mps, target_x_m, target_y_m), one
        entry per aircraft, at most num_aircraft of them, e.g. a state read from BlueSky. Other
        options are ignored."""
        if seed is not None:
            self._core.seed(_seed_value(seed))
        scene = None
        if options is not None:
            if not isinstance(options, dict):
                raise _core.Error(f"reset(options = {options!r}): must be a dict")
            scene = options.get("scene")   # other keys are ignored, as PettingZoo's API expects
        if scene is not None:
            if not isinstance(scene, dict):
                raise _core.Error("reset(options={'scene': S}): S must be a dict of arrays")
            self._core.reset_env_to(0, scene)
        else:
            self._core.reset_all()
        self.agents = self.possible_agents[:self._core.num_aircraft(0)]
        return self._observations(), {a: {} for a in self.agents}

    def step(self, actions):
        if not self.agents:
            raise _core.Error("step: the episode is over (or not begun): call reset() first")
        a = self._actions
        a.fill(0.0)
        for agent, act in actions.items():
            i = self._index.get(agent)
            if i is None or i >= len(self.agents):
                raise _core.Error(f"actions: {agent!r} is not an agent of this episode "
                                  f"(agents: {self.agents[0]} ... {self.agents[-1]})")
            v = np.asarray(act, dtype=np.float64)
            if v.shape != (2,):
                raise _core.Error(f"actions[{agent!r}] has shape {v.shape}: must be (2,) "
                                  "(heading change, speed change in [-1, 1])")
            a[0, i] = v
        missing = [ag for ag in self.agents if ag not in actions]
        if missing:
            raise _core.Error(f"actions: no action for {', '.join(missing[:3])}"
                              f"{' ...' if len(missing) > 3 else ''}: every live agent acts every step")
        step_obs, rewards, intrusion, nearest, drift, done = self._core.step(a)
        live = self.agents
        obs = self._observations(step_obs)
        finished = bool(done[0])
        rew = {ag: float(rewards[0, i]) for i, ag in enumerate(live)}
        terminations = {ag: False for ag in live}
        truncations = {ag: finished for ag in live}
        infos = {ag: {"intrusion": bool(intrusion[0, i]), "nearest_m": float(nearest[0, i]),
                      "drift_deg": float(drift[0, i])} for i, ag in enumerate(live)}
        if finished:
            self.agents = []
        return obs, rew, terminations, truncations, infos

    def render(self):
        if self.render_mode is None:
            import warnings
            warnings.warn("render(): the env was made with render_mode=None; "
                          "pass render_mode='rgb_array'", stacklevel=2)
            return None
        step = self._core.step_index(0)
        return self._core.render_rgb(0, self.render_size, f"step {step}")

    def close(self):
        pass

    # -- beyond PettingZoo ----------------------------------------------------------------------
    def episode_metrics(self):
        """The finished episode's measures, with the keys and meanings of one episode of
        `skysep eval --json --per-episode`."""
        if self._core.episode_index(0) == 0 or not self._core.done(0):
            raise _core.Error(f"episode_metrics(): the episode is not over "
                              f"({max(self._core.step_index(0), 0)} of {self.max_cycles} steps)")
        return self._core.episode_metrics(0)

    def scene(self):
        """The current scene in SI units: x_m, y_m (east, north), track_rad (compass), speed_mps,
        target_x_m, target_y_m, one entry per aircraft of the scenario."""
        return self._core.scene(0)

    @property
    def action_limits(self):
        """How an action moves an aircraft: heading change a[0] x max_heading_change_rad and
        speed change a[1] x max_speed_change_mps per step of dt_s, the speed held in
        [min_speed_mps, max_speed_mps] (a dict of those keys)."""
        return self._core.action_limits

    @property
    def feature_names(self):
        return self._core.feature_names

    def _check_agent(self, agent):
        if agent not in self._index:
            raise _core.Error(f"agent {agent!r}: not one of {self.possible_agents[0]} ... "
                              f"{self.possible_agents[-1]}")

    def _observations(self, scene_obs=None):
        if not self.agents:
            return {}
        if self._core.tokens:
            tokens, mask = self._core.agent_tokens(0)
            mask = mask.astype(np.int8)
            return {ag: {"tokens": tokens[i], "mask": mask[i]} for i, ag in enumerate(self.agents)}
        obs = (self._core.observations() if scene_obs is None else scene_obs)[0]
        return {ag: obs[i] for i, ag in enumerate(self.agents)}

    def _actions_from(self, batch):
        """A policy's (1, M, 2) array as this env's action dict (views, not copies)."""
        out = batch[0]
        return {ag: out[i] for i, ag in enumerate(self.agents)}


def _seed_value(seed):
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise _core.Error(f"seed = {seed!r}: must be a non-negative int")
    return int(seed)


def parallel_env(**kwargs):
    """A PettingZoo Parallel environment of skysep's simulator.

    profile: "paper" or "atcenv"; num_aircraft: int, or (min, max) for mixed traffic;
    observation: "rel-fnn", "abs-fnn", "rel-transformer", "abs-transformer" or "rel-gru" (the
    rel-transformer's tokens, for a rel-gru policy; normalised as in
    training); max_cycles: steps per episode (default: the profile's 150); render_mode: None or
    "rgb_array"; set: any env config field, e.g. {"env.separation_m": 8000}.
    """
    return SkysepParallelEnv(**kwargs)
