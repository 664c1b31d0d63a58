#!/usr/bin/env python3
"""The dashboard in a real browser: a short all-in-one run over DDS (2 actors), `skysep monitor
--http` watching it, Debian's Chromium (headless) loading the page. Checks that the curves show
the run's episodes (the count on the page equals episodes.csv's), the verdict is there, the
airspace view draws the aircraft, a killed actor turns red within 5 s, /metrics agrees with the
run's own files, and the run's TensorBoard event file holds every episode.

  dashboard_browser_test.py SKYSEP SOURCE_DIR DOMAIN [--screenshot PNG]

Exit 0 pass, 1 fail, 77 skipped (no Chromium)."""
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "common"))
import tfevents_check  # noqa: E402

AIRCRAFT = 6
EPISODES = 80


def fail(why):
    print(f"FAIL: {why}")
    sys.exit(1)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get(url, timeout=5):
    with urllib.request.urlopen(url, timeout=timeout) as r:
        return r.status, r.read().decode()


def wait_for(pred, seconds, step=0.25):
    end = time.time() + seconds
    while time.time() < end:
        if pred():
            return True
        time.sleep(step)
    return False


def csv_rows(path):
    try:
        with open(path) as f:
            return max(0, sum(1 for _ in f) - 1)
    except FileNotFoundError:
        return 0


def find_actor(config, actor_id):
    """The pid of the actor process of this run (its command line names the run's config)."""
    want = f"actor --actor-id {actor_id} --config {config}"
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmd = open(f"/proc/{pid}/cmdline", "rb").read().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if want in cmd:
            return int(pid)
    return 0


def dom(chromium, url, budget_ms=6000):
    out = subprocess.run(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--user-data-dir=" + tempfile.mkdtemp(prefix="skysep_chromium_"),
         f"--virtual-time-budget={budget_ms}", "--dump-dom", url],
        capture_output=True, text=True, timeout=120)
    return out.stdout


def screenshot(chromium, url, path):
    subprocess.run(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--hide-scrollbars",
         "--user-data-dir=" + tempfile.mkdtemp(prefix="skysep_chromium_"),
         "--window-size=1400,1100", "--virtual-time-budget=6000", f"--screenshot={path}", url],
        capture_output=True, timeout=120)


def main(argv):
    skysep, source, domain = argv[0], argv[1], argv[2]
    shot = argv[argv.index("--screenshot") + 1] if "--screenshot" in argv else None
    chromium = shutil.which("chromium")
    if not chromium:
        print("SKIP: Debian's chromium is not installed (deploy/install-deps.sh --dashboard)")
        return 77
    work = tempfile.mkdtemp(prefix="skysep_dashboard_")
    run_dir = os.path.join(work, "db")
    config = os.path.join(run_dir, "config.txtpb")
    port = free_port()
    common = ["--set", f"transport.domain_id={domain}", "--set", f"run.out_dir={work}"]
    # The monitor first: it makes the run's credentials and sees every episode.
    monitor = subprocess.Popen([skysep, "monitor", "--run", "db", "--http", f"127.0.0.1:{port}",
                                "--interval", "1"] + common,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    base = f"http://127.0.0.1:{port}"
    if not wait_for(lambda: _up(base), 30):
        monitor.kill()
        fail("the dashboard did not answer within 30 s:\n" + monitor.stdout.read())
    train = subprocess.Popen(
        [skysep, "train", "--transport", "dds", "--actors", "2", "--run-id", "db",
         "--episodes", str(EPISODES), "--log-level", "warn",
         "--set", f"env.num_aircraft={AIRCRAFT}", "--set", "env.episode_steps=60",
         "--set", "actor.num_envs=1", "--set", "actor.trajectory_every_episodes=5",
         "--set", "learner.batch_mode=agent_rows", "--set", "learner.batch_size=64",
         "--set", "learner.hidden=32", "--set", "learner.update_every_env_steps=2",
         "--set", "replay.min_size_transitions=240", "--set", "replay.error_buffer=5000"] + common,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        csv = os.path.join(run_dir, "episodes.csv")
        if not wait_for(lambda: csv_rows(csv) >= 10, 120):
            fail("the run logged no 10 episodes within 120 s")
        page = dom(chromium, base + "/?run=db")
        m = re.search(r'id="episode-count">(\d+)<', page)
        if not m or int(m.group(1)) < 1:
            fail("the page shows no episodes:\n" + page[:3000])
        m = re.search(r'id="verdict" class="v-([a-z-]+)">([a-z-]+)<', page)
        if not m or m.group(2) not in ("learner-bound", "actor-bound", "balanced", "filling"):
            fail(f"no verdict on the page: {m and m.group(0)}")
        print(f"page: {m.group(2)} verdict")
        m = re.search(r'id="airspace"[^>]*data-aircraft="(\d+)"', page)
        if not m or int(m.group(1)) != AIRCRAFT:
            fail(f"the airspace view drew {m and m.group(1)} aircraft, want {AIRCRAFT}")
        if 'data-process="actor-1" data-state="up"' not in page:
            fail("actor-1 is not shown as up")

        # A killed actor turns red within 5 s (the supervisor starts actor-2 in its place; the
        # run goes on).
        pid = find_actor(config, 1)
        if not pid:
            fail("actor-1's process not found")
        os.kill(pid, signal.SIGKILL)
        killed = time.time()
        silent = wait_for(lambda: _actor_silent(base, "actor-1"), 10, 0.1)
        red_after = time.time() - killed
        page = dom(chromium, base + "/?run=db", 2500)
        if not silent or red_after > 5:
            fail(f"actor-1 was not shown silent within 5 s of its kill ({red_after:.1f} s)")
        if 'data-process="actor-1" data-state="silent"' not in page:
            fail("the page does not show the killed actor-1 silent")
        print(f"a killed actor turned red after {red_after:.1f} s")

        out, _ = train.communicate(timeout=300)
        if train.returncode != 0:
            fail("train failed:\n" + out)
        rows = csv_rows(csv)
        time.sleep(1.5)
        page = dom(chromium, base + "/?run=db")
        m = re.search(r'id="episode-count">(\d+)<', page)
        if not m or int(m.group(1)) != rows:
            fail(f"the page counts {m and m.group(1)} episodes, episodes.csv {rows}")
        print(f"page and episodes.csv: {rows} episodes")

        # /metrics against the run's files.
        status, text = get(base + "/metrics")
        metrics = {}
        for line in text.splitlines():
            if line.startswith("#"):
                continue
            mm = re.match(r'^([a-z_][a-z0-9_]*)\{([^}]*)\} (\S+)$', line)
            if not mm:
                fail(f"/metrics: not a sample line: {line}")
            metrics[mm.group(1) + "{" + mm.group(2) + "}"] = float(mm.group(3))
        episodes_metric = metrics.get('skysep_episodes_total{run="db",role="actor"}')
        if episodes_metric != rows:
            fail(f"/metrics episodes {episodes_metric} != {rows}")
        with open(csv) as f:
            last = f.read().strip().splitlines()[-1].split(",")
        updates = metrics.get('skysep_learner_updates_total{run="db",role="learner",rank="0"}', -1)
        if not 0 < updates:
            fail(f"/metrics learner updates {updates}")
        if updates < int(last[4]) * 0.5:
            fail(f"/metrics learner updates {updates} far below the csv's {last[4]}")
        print(f"/metrics: {rows} episodes, {updates:.0f} updates (csv's last row {last[4]})")

        # The TensorBoard event file, read by the independent reader.
        tb = os.path.join(run_dir, "tensorboard")
        files = sorted(f for f in os.listdir(tb) if "tfevents" in f)
        events = [e for f in files for e in tfevents_check.read(os.path.join(tb, f))]
        steps = [e["step"] for e in events for tag, _ in e.get("scalars", []) if tag == "rollout/ep_rew_mean"]
        if steps != list(range(1, rows + 1)):
            fail(f"the event files hold rollout/ep_rew_mean at {len(steps)} steps, want 1..{rows}")
        print(f"tensorboard: {len(files)} file(s), rollout/ep_rew_mean at steps 1..{rows}")

        if shot:
            screenshot(chromium, base + "/?run=db", shot)
            print(f"screenshot: {shot}")
        return 0
    finally:
        for p in (train, monitor):
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
        shutil.rmtree(work, ignore_errors=True)


def _up(base):
    try:
        return get(base + "/api/runs", 1)[0] == 200
    except OSError:
        return False


def _actor_silent(base, name):
    try:
        s = json.loads(get(base + "/api/run?id=db", 2)[1])
    except (OSError, ValueError):
        return False
    return any(a["name"] == name and a["silent"] for a in s["actors"])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
