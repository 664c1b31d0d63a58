""" SKYSEP: flies a trained skysep policy in BlueSky.

    PLUGINS LOAD SKYSEP
    SKYSEP POLICY RUN_DIR_OR_CHECKPOINT [INTERVAL_S [LAT0 LON0]]
    SKYSEP OFF
    SKYSEP            (what it flies)

Every INTERVAL_S seconds of simulation (default: the policy's step, 5 s) it reads BlueSky's
traffic, projects it into skysep's plane about LAT0,LON0 (default: the traffic's mean position
when the policy starts; 0,0 for `skysep scenarios export`'s files), builds the policy's
observation with skysep's own code (the `skysep` Python package: the normalisation trained
with), and gives every aircraft the change the policy asks for, as it was trained to act: a new
heading of track + a[0] x the profile's largest heading change and a new speed of TAS + a[1] x its
largest speed change, held in the profile's speed range, through BlueSky's autopilot (HDG, SPD).
BlueSky then turns at its bank-limited rate and accelerates within its performance model, where
skysep turns within a step. Each aircraft's target is its route's last waypoint when it first
flies under the policy (else a point 1,000 km ahead). Conflict detection stays BlueSky's, so
BlueSky counts the losses of separation; set RESO OFF so that only the policy resolves.
"""
import math

import numpy as np

from bluesky import core, stack, traf, sim
from bluesky.tools import aero

R_EARTH = 6371000.0  # the projection of integrations/bluesky/geo.h (kwikdist's radius)
AHEAD_M = 1e6


def init_plugin():
    ''' Plugin initialisation function. '''
    SkysepPilot()
    config = {
        'plugin_name': 'SKYSEP',
        'plugin_type': 'sim',
    }
    return config


class SkysepPilot(core.Entity):
    ''' The policy that flies every aircraft. '''

    def __init__(self):
        super().__init__()
        self.policy = None
        self.path = ''
        self.env = None
        self.interval = 5.0
        self.origin = None
        self.given_origin = None
        self.next_t = 0.0
        self.targets = {}
        self.decisions = 0

    def reset(self):
        ''' IC and RESET: the policy stays loaded; its clock, origin and targets start again. '''
        super().reset()
        self.next_t = 0.0
        self.origin = self.given_origin
        self.targets = {}
        self.decisions = 0

    @stack.command(name='SKYSEP')
    def command(self, cmd: 'txt' = '', path: 'word' = '', interval: float = 0.0,
                lat0: float = None, lon0: float = None):
        ''' SKYSEP POLICY path [interval_s [lat0 lon0]] | SKYSEP OFF: fly a skysep policy. '''
        if not cmd:
            if self.policy is None:
                return True, 'SKYSEP: no policy (SKYSEP POLICY RUN_DIR [INTERVAL_S [LAT0 LON0]])'
            return True, (f'SKYSEP: {self.policy!r} every {self.interval:g} s, '
                          f'{self.decisions} decisions so far')
        if cmd == 'OFF':
            self.policy = None
            self.env = None
            return True, 'SKYSEP: off'
        if cmd != 'POLICY':
            return False, f'SKYSEP {cmd}: POLICY or OFF'
        try:
            import skysep
        except ImportError as e:
            return False, (f'SKYSEP: the skysep Python package is not importable ({e}): put '
                           'skysep\'s build/python on PYTHONPATH')
        if path.endswith('.onnx'):
            return False, (f'SKYSEP POLICY {path}: an ONNX file needs ONNX Runtime for Python, '
                           'which Debian 12 does not package: name the run directory or '
                           'checkpoint it was exported from')
        if interval < 0 or (interval == 0 and path == ''):
            return False, 'SKYSEP POLICY: interval must be a positive number of seconds'
        if (lat0 is None) != (lon0 is None):
            return False, 'SKYSEP POLICY: give both LAT0 and LON0, or neither'
        try:
            policy = skysep.load_policy(path, deterministic=True)
        except (OSError, skysep.Error) as e:
            return False, f'SKYSEP POLICY {path}: {e}'
        self.policy = policy
        self.path = path
        self.env = None
        self.given_origin = None if lat0 is None else (float(lat0), float(lon0))
        self.origin = self.given_origin
        self.next_t = sim.simt
        self.targets = {}
        self.decisions = 0
        probe = skysep.parallel_env(profile=policy.info['profile'], num_aircraft=1,
                                    observation=policy.observation)
        self.interval = interval if interval > 0 else probe.action_limits['dt_s']
        return True, f'SKYSEP: flying {policy!r} every {self.interval:g} s'

    def _project(self, lat, lon):
        lat0, lon0 = self.origin
        dlon = (np.asarray(lon) - lon0 + 540.0) % 360.0 - 180.0
        return (np.radians(dlon) * R_EARTH * math.cos(math.radians(lat0)),
                np.radians(np.asarray(lat) - lat0) * R_EARTH)

    def _target(self, i, x, y, trk):
        acid = traf.id[i]
        if acid not in self.targets:
            route = traf.ap.route[i]
            if route.nwp > 0:
                tx, ty = self._project(route.wplat[-1], route.wplon[-1])
                self.targets[acid] = (float(tx), float(ty))
            else:
                self.targets[acid] = (x + AHEAD_M * math.sin(trk), y + AHEAD_M * math.cos(trk))
        return self.targets[acid]

    @core.timed_function(name='skysep_policy', dt=0, hook='preupdate')
    def update(self):
        ''' Acts at the start of every interval. '''
        if self.policy is None or traf.ntraf == 0 or sim.simt < self.next_t - 1e-9:
            return
        self.next_t += self.interval
        import skysep
        n = traf.ntraf
        if self.origin is None:
            self.origin = (float(np.mean(traf.lat)), float(np.mean(traf.lon)))
        x, y = self._project(traf.lat, traf.lon)
        trk = np.radians(traf.trk) % (2 * math.pi)
        tas = np.array(traf.tas, dtype=float)
        targets = [self._target(i, x[i], y[i], trk[i]) for i in range(n)]
        if self.env is None or self.env.max_num_agents < n:
            self.env = skysep.parallel_env(profile=self.policy.info['profile'], num_aircraft=n,
                                           observation=self.policy.observation)
        scene = {'x_m': x, 'y_m': y, 'track_rad': trk, 'speed_mps': tas,
                 'target_x_m': np.array([t[0] for t in targets]),
                 'target_y_m': np.array([t[1] for t in targets])}
        self.env.reset(options={'scene': scene})
        actions = self.policy(self.env)
        lim = self.env.action_limits
        a = np.clip(np.array([actions[f'aircraft_{i}'] for i in range(n)]), -1.0, 1.0)
        hdg = np.degrees(trk + a[:, 0] * lim['max_heading_change_rad']) % 360.0
        spd = np.clip(tas + a[:, 1] * lim['max_speed_change_mps'], lim['min_speed_mps'],
                      lim['max_speed_mps'])
        idx = np.arange(n)
        traf.ap.selhdgcmd(idx, hdg)
        traf.ap.selspdcmd(idx, aero.vtas2cas(spd, traf.alt))
        self.decisions += 1
