"""skysep's scenarios in the real BlueSky (issue 42's round trip): an exported scenario starts in
BlueSky where it starts in skysep, keeps its speeds, flies skysep's no-drift geometry with
resolution off, and BlueSky's own super-conflict imports as BlueSky builds it. BlueSky is not a
Debian package: ctest runs this file against ../shared/thirdparty's copy (with_thirdparty.sh,
never skipped there) and skips it plainly where that folder is absent."""

import csv
import math
import os
import subprocess
import sys

import pytest

pytest.importorskip("bluesky")
pytest.importorskip("openap")

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "integrations", "bluesky"))
import fly  # noqa: E402

import numpy as np  # noqa: E402

# BlueSky's geo functions build numpy matrices.
pytestmark = pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")

SKYSEP = os.environ.get("SKYSEP_BINARY", "skysep")


def skysep(*args):
    r = subprocess.run([SKYSEP, *args], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return r


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


REL_FNN = os.path.join(HERE, "..", "..", "docs", "results", "variants", "runs", "rel-fnn-s1",
                       "actor.skyckpt")   # paper profile, 1,000 episodes


@pytest.fixture(scope="module")
def bs():
    return fly.start(plugin=True)   # links the SKYSEP plugin into the workdir


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """100 scenarios of each profile, as `skysep scenarios export` writes them."""
    out = {}
    for profile in ("paper", "atcenv"):
        d = tmp_path_factory.mktemp(profile)
        skysep("scenarios", "export", "--seed", "5", "--episodes", "100", "--profile", profile,
               "--out", str(d / "scn"))
        out[profile] = d / "scn"
    return out


def by_file(states):
    out = {}
    for r in states:
        out.setdefault(r["file"], []).append(r)
    return out


def test_every_exported_scenario_starts_in_bluesky_where_skysep_starts_it(bs, exported):
    from bluesky.tools import geo
    worst = {"pos": 0.0, "hdg": 0.0, "tas": 0.0, "dist": 0.0}
    files = 0
    for profile, d in exported.items():
        sep = 9260.0 if profile == "paper" else 10000.0
        for name, aircraft in sorted(by_file(rows(d / "states.csv")).items()):
            fly.load(bs, d / name)
            files += 1
            assert bs.traf.ntraf == len(aircraft)
            assert list(bs.traf.id) == [a["id"] for a in aircraft]
            info = fly.ScnInfo(d / name)
            x, y = fly.project(info.origin, bs.traf.lat, bs.traf.lon)
            sx = np.array([float(a["x_m"]) for a in aircraft])
            sy = np.array([float(a["y_m"]) for a in aircraft])
            track = np.array([float(a["track_rad"]) for a in aircraft])
            speed = np.array([float(a["speed_mps"]) for a in aircraft])
            worst["pos"] = max(worst["pos"], np.abs(x - sx).max(), np.abs(y - sy).max())
            dh = np.abs((bs.traf.hdg - np.degrees(track) + 180) % 360 - 180)
            worst["hdg"] = max(worst["hdg"], dh.max())
            worst["tas"] = max(worst["tas"], np.abs(bs.traf.tas - speed).max())
            assert np.allclose(bs.traf.alt, 30000 * 0.3048)
            # BlueSky's detection measures with kwikqdrdist: skysep's distances within 0.1 %.
            _, dist = geo.kwikqdrdist_matrix(np.asmatrix(bs.traf.lat), np.asmatrix(bs.traf.lon),
                                             np.asmatrix(bs.traf.lat), np.asmatrix(bs.traf.lon))
            dist = np.asarray(dist) * 1852.0
            planar = np.hypot(sx[:, None] - sx[None, :], sy[:, None] - sy[None, :])
            iu = np.triu_indices(len(sx), 1)
            worst["dist"] = max(worst["dist"], np.abs(dist[iu] / planar[iu] - 1).max())
            # Detection and resolution as the file set them.
            assert np.allclose(bs.traf.cd.rpz, sep)
            assert np.allclose(bs.traf.cd.dtlookahead, 300.0)
            assert bs.traf.cr.resofach == pytest.approx(1.01)
    assert files == 200
    assert worst["pos"] <= 1.0, worst
    assert worst["hdg"] <= 0.01, worst
    assert worst["tas"] <= 0.01, worst
    assert worst["dist"] <= 1e-3, worst


def test_bluesky_keeps_every_exported_speed(bs, exported):
    d = exported["paper"]
    for name, aircraft in sorted(by_file(rows(d / "states.csv")).items())[:5]:
        fly.load(bs, d / name)
        speed = np.array([float(a["speed_mps"]) for a in aircraft])
        while bs.sim.simt < 30.0:
            bs.sim.step()
        # OpenAP's B744 envelope at FL300 holds 200 to 250 m/s: nothing clipped.
        assert np.abs(bs.traf.tas - speed).max() < 0.01, name


def test_no_resolution_in_bluesky_is_no_drift_in_skysep(bs, exported, tmp_path):
    d = exported["paper"]
    sub = tmp_path / "two"
    sub.mkdir()
    for name in ("scenario-00000.scn", "scenario-00001.scn"):
        (sub / name).write_text((d / name).read_text())
    skysep("eval", "--scenarios", str(sub), "--policy", "no-drift",
           "--scenarios-csv", str(tmp_path / "skysep.csv"))
    ours = rows(tmp_path / "skysep.csv")
    for k, name in enumerate(("scenario-00000.scn", "scenario-00001.scn")):
        theirs = fly.fly(bs, sub / name, reso="OFF")
        assert theirs["los_events"] == int(ours[k]["los_events"]), name
        assert theirs["bluesky_los_events"] == theirs["los_events"], name
        assert theirs["min_separation_m"] == pytest.approx(float(ours[k]["min_separation_m"]),
                                                           rel=0.05, abs=50), name


def test_bluesky_super_conflict_imports_as_bluesky_builds_it(bs, tmp_path):
    scn = tmp_path / "super.scn"
    scn.write_text("00:00:00.00>PLUGINS LOAD SYNTHETIC\n00:00:00.00>SYN SUPER 12\n")
    skysep("scenarios", "import", str(scn), "--origin", "0,0",
           "--states-csv", str(tmp_path / "super.csv"))
    ours = rows(tmp_path / "super.csv")
    fly.load(bs, scn)
    assert bs.traf.ntraf == 12 == len(ours)
    assert list(bs.traf.id) == [r["id"] for r in ours]
    x, y = fly.project((0.0, 0.0), bs.traf.lat, bs.traf.lon)
    assert np.abs(x - np.array([float(r["x_m"]) for r in ours])).max() < 1e-3
    assert np.abs(y - np.array([float(r["y_m"]) for r in ours])).max() < 1e-3
    track = np.degrees([float(r["track_rad"]) for r in ours])
    assert np.abs((bs.traf.hdg - track + 180) % 360 - 180).max() < 1e-9
    assert np.abs(bs.traf.tas - np.array([float(r["speed_mps"]) for r in ours])).max() < 1e-9


def test_a_file_skysep_refuses_names_its_line(tmp_path):
    scn = tmp_path / "bad.scn"
    scn.write_text("00:00:00.00>CRE A B744 0 0 90 FL300 250\n00:00:00.00>LNAV A OFF\n")
    r = subprocess.run([SKYSEP, "scenarios", "import", str(scn)], capture_output=True, text=True)
    assert r.returncode != 0
    assert f"{scn}:2: LNAV: a command skysep cannot represent" in r.stderr + r.stdout


def test_the_skysep_plugin_flies_the_policy_as_skysep_would(bs, exported):
    """The plugin's first decision is the one skysep's package makes on the same state, and it
    keeps deciding every 5 s beside BlueSky's conflict detection."""
    import skysep
    d = exported["paper"]
    name = "scenario-00003.scn"
    aircraft = by_file(rows(d / "states.csv"))[name]
    fly.load(bs, d / name)
    from bluesky.stack import simstack
    for cmd in ("RESO OFF", "PLUGINS LOAD SKYSEP", f"SKYSEP POLICY {REL_FNN} 5 0 0"):
        bs.stack.stack(cmd)
    simstack.process()
    pilot = sys.modules["bluesky.plugins.skysep_policy"].SkysepPilot.instance()
    assert pilot.policy is not None and pilot.interval == 5.0
    bs.sim.step()   # the plugin acts before BlueSky moves the aircraft
    assert pilot.decisions == 1
    policy = skysep.load_policy(REL_FNN)
    env = skysep.parallel_env(profile="paper", num_aircraft=len(aircraft), observation="rel-fnn")
    keys = ("x_m", "y_m", "track_rad", "speed_mps", "target_x_m", "target_y_m")
    env.reset(options={"scene": {k: np.array([float(a[k]) for a in aircraft]) for k in keys}})
    act = policy(env)
    a = np.array([act[f"aircraft_{i}"] for i in range(len(aircraft))])
    track = np.array([float(a_["track_rad"]) for a_ in aircraft])
    expect = np.degrees(track + np.clip(a[:, 0], -1, 1) * math.radians(25)) % 360
    assert np.abs((bs.traf.ap.trk - expect + 180) % 360 - 180).max() < 0.01
    assert not bs.traf.swlnav.any()   # the policy steers, not the route
    assert np.abs(a[:, 0]).max() > 0   # it did ask for a turn
    while bs.sim.simt < 100.0 - 1e-9:
        bs.sim.step()
    assert pilot.decisions == 20
    bs.stack.stack("SKYSEP OFF")
    simstack.process()
    assert pilot.policy is None


def test_the_plugin_refuses_what_it_cannot_fly(bs):
    import bluesky.stack as stack
    pilot = sys.modules["bluesky.plugins.skysep_policy"].SkysepPilot.instance()
    ok, msg = pilot.command("POLICY", "/nonexistent/run", 5.0)
    assert not ok and "/nonexistent/run" in msg
    ok, msg = pilot.command("POLICY", "policy.onnx", 5.0)
    assert not ok and "ONNX Runtime" in msg
    ok, msg = pilot.command("POLICY", REL_FNN, -1.0)
    assert not ok and "interval" in msg
    ok, msg = pilot.command("FLY")
    assert not ok
    assert stack is not None


def test_mvp_bluesky_decides_as_bluesky_does_on_the_same_state(bs, exported):
    """skysep's mvp:bluesky resolves as BlueSky's RESO MVP (statebased.py, mvp.py, pastcpa.py)
    on the same state: the same aircraft resolving, the same resolution tracks and speeds.
    BlueSky then caps the resolved ground speed with OpenAP's CAS envelope (vmax 180 m/s for a
    B744, below skysep's 200 m/s floor): lifted here to compare the algorithm itself."""
    import skysep
    from bluesky.stack import simstack
    d = exported["paper"]
    keys = ("x_m", "y_m", "track_rad", "speed_mps", "target_x_m", "target_y_m")
    resolving = 0
    for name, aircraft in sorted(by_file(rows(d / "states.csv")).items())[:20]:
        fly.load(bs, d / name)
        bs.stack.stack("RESO MVP")
        simstack.process()
        assert bs.traf.cr.resofach == pytest.approx(1.05)   # settings.cfg's, not the file's
        bs.stack.stack("RFACH 1.01")
        simstack.process()
        assert bs.traf.perf.vmax.max() <= 180.0   # the cap this comparison lifts
        bs.traf.perf.vmax[:] = 1e9
        bs.traf.perf.vmin[:] = 0.0
        t = bs.traf
        t.cd.update(t, t)
        t.cr.update(t.cd, t, t)
        t.resnav.update(t.cd, t, t)
        active = np.array(t.cr.active, dtype=bool)
        env = skysep.parallel_env(profile="paper", num_aircraft=len(aircraft))
        env.reset(options={"scene": {k: np.array([float(a[k]) for a in aircraft]) for k in keys}})
        act = skysep.policies.MVP.bluesky()(env)
        a = np.array([act[f"aircraft_{i}"] for i in range(len(aircraft))])
        track = np.array([float(r["track_rad"]) for r in aircraft])
        speed = np.array([float(r["speed_mps"]) for r in aircraft])
        ours_active = (np.abs(a) > 1e-9).any(axis=1)
        assert (ours_active == active).all(), name
        # What BlueSky asks for, as one step's action: its resolution track and speed, the
        # speed in skysep's range, each change over one step's largest (25 deg, 50 m/s).
        turn = (t.cr.trk - np.degrees(track) + 180) % 360 - 180
        want_hdg = np.clip(turn / 25.0, -1, 1)
        want_spd = np.clip((np.clip(t.cr.tas, 200.0, 250.0) - speed) / 50.0, -1, 1)
        assert np.abs(a[active, 0] - want_hdg[active]).max(initial=0) < 0.05 / 25, name
        assert np.abs(a[active, 1] - want_spd[active]).max(initial=0) < 0.05 / 50, name
        resolving += int(active.sum())
    assert resolving >= 20   # the comparison saw real resolutions
