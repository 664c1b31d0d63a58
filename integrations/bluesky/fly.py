#!/usr/bin/env python3
"""Flies BlueSky scenario files in headless BlueSky and measures each as `skysep eval` does.

    PYTHONPATH=<bluesky, openap> BLUESKY_WORKDIR=<dir> /usr/bin/python3 \\
        integrations/bluesky/fly.py DIR_OR_FILE --reso OFF|MVP --out rows.csv

Each file is loaded with IC (which resets BlueSky and every setting, so the file's own ASAS,
ZONER, DTLOOK and RFACH lines set detection and resolution), then --reso selects BlueSky's
resolution. Every --dt seconds (skysep's step, 5 s) for --steps intervals (150) the traffic is
sampled, projected into skysep's plane about the file's `# skysep-origin:` (else the aircraft's
mean position) and measured as skysep measures a post-step state (common/sim/metrics.h): LoS
events (a pair closer than the separation now and not at the previous sample), minimum
separation, extra path, drift, reward and intrusions under the file's `# skysep-profile:`.
Beside them, BlueSky's own count: the pairs its detection adds to `lospairs_all` (a pair that
enters loss of separation, checked at every detection update).

The rows have `skysep eval --scenarios-csv`'s columns, so docs/results/bluesky/make_table.py can
pair them scenario by scenario.
"""
import argparse
import csv
import math
import os
import sys
import time

import numpy as np

R_EARTH = 6371000.0  # bluesky/tools/geo kwikdist's radius, and skysep's projection's
NM = 1852.0

# skysep's profiles (common/sim/params.h): separation (BlueSky's ZONER overrides it) and how an
# aircraft's intrusion penalty counts intruders.
PROFILES = {"paper": {"separation_m": 9260.0, "per_intruder": False},
            "atcenv": {"separation_m": 10000.0, "per_intruder": True}}

MEASURES = ["reward", "intrusions", "drift_deg", "los_per_aircraft_hour", "min_separation_frac",
            "intrusion_free_share", "extra_path_pct", "heading_change_deg", "speed_change_mps"]


class ScnInfo:
    """What fly.py reads from a file itself: the projection, the profile, ZONER and waypoints."""

    def __init__(self, path):
        self.path = path
        self.origin = None
        self.profile = "paper"
        self.separation_m = None
        self.rfach = None
        self.targets = {}
        with open(path) as f:
            for raw in f:
                line = raw.strip()
                if line.startswith("# skysep-origin:"):
                    lat, lon = line.split(":", 1)[1].split(",")
                    self.origin = (float(lat), float(lon))
                elif line.startswith("# skysep-profile:"):
                    self.profile = line.split(":", 1)[1].strip()
                if line.startswith("#") or ">" not in line:
                    continue
                for cmd in line.split("#")[0].split(">", 1)[1].split(";"):
                    args = cmd.replace(",", " ").split()
                    if not args:
                        continue
                    name = args[0].upper()
                    if name in ("ADDWPT", "DEST") and len(args) == 4:
                        self.targets[args[1].upper()] = (float(args[2]), float(args[3]))
                    elif name in ("ZONER", "PZR", "RPZ", "PZRADIUS") and len(args) == 2:
                        self.separation_m = float(args[1]) * NM
                    elif name in ("RFACH", "RESOFACH", "HRFAC", "HRESOFAC") and len(args) == 2:
                        self.rfach = float(args[1])
        if self.profile not in PROFILES:
            raise SystemExit(f"{path}: unknown skysep-profile '{self.profile}'")
        if self.separation_m is None:
            self.separation_m = PROFILES[self.profile]["separation_m"]


def project(origin, lat, lon):
    """skysep's plane (integrations/bluesky/geo.h): x = R dlon cos(lat0), y = R dlat."""
    lat0, lon0 = origin
    dlon = (np.asarray(lon) - lon0 + 540.0) % 360.0 - 180.0
    x = np.radians(dlon) * R_EARTH * math.cos(math.radians(lat0))
    y = np.radians(np.asarray(lat) - lat0) * R_EARTH
    return x, y


class Measure:
    """skysep's SafetyAccumulator and EpisodeAccumulator over sampled states."""

    def __init__(self, info, x, y, trk, spd, tx, ty, dt):
        self.sep = info.separation_m
        self.per_intruder = PROFILES[info.profile]["per_intruder"]
        self.dt = dt
        self.n = len(x)
        self.prev = (x, y, trk, spd)
        self.tx, self.ty = tx, ty
        self.to_target = np.hypot(tx - x, ty - y)
        self.intruding = self._pairs(x, y)[0]
        self.los = 0
        self.min_sep = math.inf
        self.flown = self.progress = self.dpsi = self.dv = 0.0
        self.reward = self.intrusions = self.drift = 0.0
        self.steps = 0

    def _pairs(self, x, y):
        d = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
        np.fill_diagonal(d, np.inf)
        close = d < self.sep
        iu = np.triu_indices(self.n, 1)
        pairs = {(int(i), int(j)) for i, j in zip(*iu) if close[i, j]}
        return pairs, d, close

    def add(self, x, y, trk, spd):
        pairs, d, close = self._pairs(x, y)
        self.los += len(pairs - self.intruding)
        self.intruding = pairs
        if self.n > 1:
            self.min_sep = min(self.min_sep, float(d.min()))
        px, py, ptrk, pspd = self.prev
        self.flown += float(np.hypot(x - px, y - py).sum())
        r = np.hypot(self.tx - x, self.ty - y)
        self.progress += float((self.to_target - r).sum())
        self.to_target = r
        dpsi = np.abs(trk - ptrk)
        dpsi = np.where(dpsi > math.pi, 2 * math.pi - dpsi, dpsi)
        self.dpsi += float(np.degrees(dpsi).sum())
        self.dv += float(np.abs(spd - pspd).sum())
        bearing = np.arctan2(self.tx - x, self.ty - y) % (2 * math.pi)
        drift = np.abs((bearing - trk + math.pi) % (2 * math.pi) - math.pi)
        intruders = close.sum(axis=1)
        penalty = intruders if self.per_intruder else (intruders > 0)
        self.reward += float(np.mean(-0.1 * drift - 1.0 * penalty))
        self.intrusions += float(np.mean(intruders > 0))
        self.drift += float(np.mean(drift))
        self.prev = (x, y, trk, spd)
        self.steps += 1

    def row(self):
        hours = self.n * self.steps * self.dt / 3600.0
        agent_steps = self.n * self.steps
        return {
            "reward": self.reward,
            "intrusions": self.intrusions,
            "drift_deg": math.degrees(self.drift / self.steps) if self.steps else 0.0,
            "los_per_aircraft_hour": self.los / hours if hours else 0.0,
            "min_separation_frac": self.min_sep / self.sep,
            "intrusion_free_share": 1.0 if self.intrusions == 0 else 0.0,
            "extra_path_pct": 100.0 * (self.flown - self.progress) / self.progress
            if self.progress > 0 else 0.0,
            "heading_change_deg": self.dpsi / agent_steps if agent_steps else 0.0,
            "speed_change_mps": self.dv / agent_steps if agent_steps else 0.0,
            "aircraft": self.n,
            "los_events": self.los,
            "min_separation_m": self.min_sep,
        }


PLUGIN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "plugins", "skysep_policy.py")


def install_plugin(workdir):
    """Links the SKYSEP plugin into BlueSky's workdir/plugins, where BlueSky looks for plugins."""
    plugins = os.path.join(workdir, "plugins")
    os.makedirs(plugins, exist_ok=True)
    link = os.path.join(plugins, "skysep_policy.py")
    if os.path.realpath(link) != os.path.realpath(PLUGIN):
        if os.path.lexists(link):
            raise SystemExit(f"{link} exists and is not skysep's plugin ({PLUGIN}): move it")
        os.symlink(PLUGIN, link)
        print(f"fly: linked the SKYSEP plugin into {plugins}", file=sys.stderr)


def start(workdir=None, plugin=False):
    """Starts BlueSky headless in this process (once); import nothing from bluesky before.
    With `plugin`, first links the SKYSEP plugin into the workdir so that BlueSky finds it."""
    workdir = workdir or os.environ.get("BLUESKY_WORKDIR")
    if plugin:
        if not workdir:
            raise SystemExit("fly: the SKYSEP plugin needs a BlueSky workdir (BLUESKY_WORKDIR)")
        install_plugin(workdir)
    import bluesky as bs
    bs.init(mode="sim", detached=True, workdir=workdir)
    return bs


def load(bs, path):
    """IC `path`, then run its t = 0 commands without advancing time."""
    from bluesky.stack import simstack
    bs.stack.stack(f"IC {os.path.abspath(path)}")
    bs.sim.step()  # runs IC: resets the simulation, queues the file's lines
    simstack.process()  # the t = 0 lines: aircraft and settings, at simt = 0
    if bs.traf.ntraf == 0:
        raise RuntimeError(f"{path}: BlueSky created no aircraft")


def state(bs, origin):
    x, y = project(origin, bs.traf.lat, bs.traf.lon)
    return x, y, np.radians(bs.traf.trk) % (2 * math.pi), np.array(bs.traf.gs, dtype=float)


def cap_mvp_speeds(bs, lo, hi):
    """A diagnostic: BlueSky's MVP clips its resolved ground speed to perf.vmin/vmax, which
    OpenAP fills with CAS limits (180 m/s for a B744, below skysep's TAS range at cruise); this
    makes the resolver clip to [lo, hi] m/s instead, leaving the performance model as it is."""
    from bluesky.traffic.asas.mvp import MVP
    resolve = getattr(MVP, "_skysep_uncapped", MVP.resolve)

    def capped(self, conf, ownship, intruder):
        perf = ownship.perf
        vmin, vmax = perf.vmin.copy(), perf.vmax.copy()
        perf.vmin[:], perf.vmax[:] = lo, hi
        try:
            return resolve(self, conf, ownship, intruder)
        finally:
            perf.vmin[:], perf.vmax[:] = vmin, vmax

    MVP._skysep_uncapped = resolve
    MVP.resolve = capped


def fly(bs, path, reso="OFF", steps=150, dt=5.0, policy=None):
    """One episode of `path` in BlueSky; returns its row. With `policy` (a run directory or
    checkpoint) the SKYSEP plugin (start(plugin=True)) flies it, acting every dt."""
    info = ScnInfo(path)
    load(bs, path)
    from bluesky.stack import simstack
    bs.stack.stack(f"RESO {reso}")
    if info.rfach is not None:
        # RESO makes a new resolver, whose factor is settings.cfg's asas_marh (1.05 in BlueSky's
        # default.cfg, where its code's default is 1.01): the file's RFACH again.
        bs.stack.stack(f"RFACH {info.rfach!r}")
    simstack.process()
    if info.origin is None:
        info.origin = (float(np.mean(bs.traf.lat)), float(np.mean(bs.traf.lon)))
    if policy is not None:
        bs.stack.stack("PLUGINS LOAD SKYSEP")
        bs.stack.stack(f"SKYSEP POLICY {policy} {dt!r} {info.origin[0]!r} {info.origin[1]!r}")
        simstack.process()
        from bluesky.core.plugin import Plugin
        if "SKYSEP" not in Plugin.loaded_plugins:
            raise SystemExit("fly: BlueSky did not load the SKYSEP plugin (see its output)")
        pilot = sys.modules["bluesky.plugins.skysep_policy"]
        if not pilot.SkysepPilot.instance().policy:
            raise SystemExit(f"fly: SKYSEP POLICY {policy} failed (see BlueSky's output)")
    ids = [i.upper() for i in bs.traf.id]
    missing = [i for i in ids if i not in info.targets]
    if missing:
        raise SystemExit(f"{path}: no waypoint for {', '.join(missing[:5])}: fly.py measures "
                         "progress to each aircraft's waypoint")
    tlat = [info.targets[i][0] for i in ids]
    tlon = [info.targets[i][1] for i in ids]
    tx, ty = project(info.origin, tlat, tlon)
    m = Measure(info, *state(bs, info.origin), tx, ty, dt)
    for k in range(steps):
        end = (k + 1) * dt
        while bs.sim.simt < end - 1e-9:
            bs.sim.step()
        m.add(*state(bs, info.origin))
    row = m.row()
    # BlueSky's own count: every pair that enters its detection's lospairs (IC cleared it).
    row["bluesky_los_events"] = len(bs.traf.cd.lospairs_all)
    return row


def scenario_files(path):
    if os.path.isdir(path):
        files = sorted(os.path.join(path, f) for f in os.listdir(path) if f.endswith(".scn"))
        if not files:
            raise SystemExit(f"{path}: no .scn files")
        return files
    return [path]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("path", help="a .scn file or a directory of them (name order)")
    ap.add_argument("--reso", default="OFF", help="BlueSky's resolution: OFF or MVP")
    ap.add_argument("--steps", type=int, default=150, help="intervals per episode")
    ap.add_argument("--dt", type=float, default=5.0, help="interval, s (skysep's step)")
    ap.add_argument("--episodes", type=int, default=0, help="only the first N files")
    ap.add_argument("--policy", default=None,
                    help="a skysep run directory or checkpoint flown by the SKYSEP plugin "
                         "(use with --reso OFF)")
    ap.add_argument("--mvp-speed-cap", default=None, metavar="LO,HI",
                    help="diagnostic: BlueSky's MVP clips resolved speeds to [LO, HI] m/s "
                         "instead of OpenAP's CAS limits")
    ap.add_argument("--label", default="", help="the policy column (default bluesky-RESO)")
    ap.add_argument("--out", required=True, help="rows CSV")
    a = ap.parse_args(argv)
    if a.steps < 1 or a.dt <= 0:
        ap.error("--steps must be >= 1 and --dt > 0")
    files = scenario_files(a.path)
    if a.episodes > 0:
        files = files[:a.episodes]
    bs = start(plugin=a.policy is not None)
    cap = None
    if a.mvp_speed_cap:
        try:
            cap = tuple(float(v) for v in a.mvp_speed_cap.split(","))
            assert len(cap) == 2 and 0 < cap[0] < cap[1]
        except (ValueError, AssertionError):
            ap.error(f"--mvp-speed-cap {a.mvp_speed_cap!r}: must be LO,HI in m/s, 0 < LO < HI")
    label = a.label or (f"bluesky-skysep:{a.policy}" if a.policy else f"bluesky-{a.reso.lower()}")
    cols = ["scenario", "policy"] + MEASURES + ["aircraft", "los_events", "min_separation_m",
                                                "bluesky_los_events", "file", "wall_s"]
    t0 = time.time()
    with open(a.out, "w", newline="") as out:
        w = csv.writer(out)
        w.writerow(cols)
        for k, f in enumerate(files):
            t = time.time()
            if cap and k == 0:
                cap_mvp_speeds(bs, *cap)
            row = fly(bs, f, a.reso, a.steps, a.dt, policy=a.policy)
            row.update(scenario=k, policy=label, file=os.path.basename(f),
                       wall_s=round(time.time() - t, 3))
            w.writerow([repr(row[c]) if isinstance(row[c], float) else row[c] for c in cols])
            out.flush()
            el = time.time() - t0
            print(f"fly: {k + 1}/{len(files)} {os.path.basename(f)} LoS {row['los_events']} "
                  f"(BlueSky {row['bluesky_los_events']}), {el:.0f} s, "
                  f"ETA {el / (k + 1) * (len(files) - k - 1):.0f} s", file=sys.stderr, flush=True)
    print(f"fly: {len(files)} scenarios in {time.time() - t0:.1f} s -> {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
