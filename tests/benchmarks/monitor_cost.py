#!/usr/bin/env python3
"""What watching costs: the same all-in-one DDS run (4 actors, 2 learner ranks) back to back,
without a monitor and with `monitor --http` and a client polling its page's API as the page
does (every 0.5 s) plus /metrics every 5 s. Reports the learner's updates/s in both, the
monitor's CPU (its own /proc counters over the run), and the latency from an episode's row
appearing in episodes.csv (the learner logs it when the report arrives) to the API showing it
(polled every 0.1 s here; the page itself polls every 0.5 s, which adds up to 0.5 s).

  monitor_cost.py SKYSEP [EPISODES=300] [DOMAIN=118]

Prints one table row per arm; the figures in docs/benchmarks.md come from it."""
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

TICK = os.sysconf("SC_CLK_TCK")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cpu_s(pid):
    with open(f"/proc/{pid}/stat") as f:
        parts = f.read().rsplit(")", 1)[1].split()
    return (int(parts[11]) + int(parts[12])) / TICK


def updates_per_s(csv):
    rows = [l.split(",") for l in open(csv).read().strip().splitlines()[1:]]
    # From the first row with updates to the last: the training phase, fill excluded.
    first = next(r for r in rows if int(r[4]) > 0)
    return (int(rows[-1][4]) - int(first[4])) / (float(rows[-1][10]) - float(first[10]))


def train(skysep, work, run, domain, episodes):
    cmd = [skysep, "train", "--transport", "dds", "--actors", "4", "--learners", "2",
           "--run-id", run, "--episodes", str(episodes), "--log-level", "warn",
           "--set", "env.num_aircraft=10", "--set", "env.episode_steps=60",
           "--set", "actor.num_envs=2", "--set", "learner.batch_mode=agent_rows",
           "--set", "learner.batch_size=256", "--set", "learner.hidden=64",
           "--set", "replay.min_size_transitions=2000",
           "--set", f"transport.domain_id={domain}", "--set", f"run.out_dir={work}"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def main(argv):
    skysep = argv[0]
    episodes = int(argv[1]) if len(argv) > 1 else 300
    domain = argv[2] if len(argv) > 2 else "118"
    work = tempfile.mkdtemp(prefix="skysep_monitor_cost_")
    try:
        # Without a monitor.
        t0 = time.time()
        p = train(skysep, work, "bare", domain, episodes)
        out, _ = p.communicate()
        if p.returncode:
            print(out)
            return 1
        bare = updates_per_s(os.path.join(work, "bare", "episodes.csv"))
        print(f"without monitor: {bare:.2f} updates/s ({time.time() - t0:.0f} s)")

        # With the dashboard and a polling client.
        port = free_port()
        mon = subprocess.Popen([skysep, "monitor", "--run", "watched", "--http", f"127.0.0.1:{port}",
                                "--interval", "5", "--set", f"transport.domain_id={domain}",
                                "--set", f"run.out_dir={work}"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(2)
        cpu0, wall0 = cpu_s(mon.pid), time.time()
        p = train(skysep, work, "watched", domain, episodes)
        csv = os.path.join(work, "watched", "episodes.csv")
        seen_csv, seen_api, stop = {}, {}, threading.Event()

        def poll():
            last, k = 0, 0
            while not stop.is_set():
                try:
                    with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/run?id=watched&since={last}", timeout=2) as r:
                        s = json.loads(r.read())
                    now = time.time()
                    for e in s["episodes"]:
                        seen_api.setdefault(e[0], now)
                        last = max(last, e[0])
                    k += 1
                    if k % 50 == 0:
                        urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=2).read()
                except (OSError, ValueError):
                    pass
                try:
                    n = sum(1 for _ in open(csv)) - 1
                    now = time.time()
                    for i in range(1, n + 1):
                        seen_csv.setdefault(i, now)
                except OSError:
                    pass
                time.sleep(0.1)

        poller = threading.Thread(target=poll)
        poller.start()
        out, _ = p.communicate()
        time.sleep(1)
        stop.set()
        poller.join()
        cpu = (cpu_s(mon.pid) - cpu0) / (time.time() - wall0)
        mon.terminate()
        mon.wait()
        if p.returncode:
            print(out)
            return 1
        watched = updates_per_s(csv)
        lat = sorted(seen_api[i] - seen_csv[i] for i in seen_csv if i in seen_api)
        print(f"with monitor --http: {watched:.2f} updates/s ({100 * (watched / bare - 1):+.1f} %), "
              f"monitor CPU {100 * cpu:.2f} % of one core")
        if lat:
            print(f"episode in episodes.csv -> in the API: median {lat[len(lat) // 2]:.2f} s, "
                  f"95th percentile {lat[int(0.95 * (len(lat) - 1))]:.2f} s over {len(lat)} episodes "
                  f"(the page polls every 0.5 s on top)")
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
