#!/usr/bin/env python3
"""What watching costs: the same all-in-one DDS run (4 actors, 2 learner ranks) back to back,
without a monitor and with `monitor --http` and a client polling its API as the page does
(every 0.5 s) plus /metrics every 5 s. Reports the learner's updates/s in both, the
monitor's CPU (its own /proc counters over the run), and the latency from an episode's row
appearing in episodes.csv (the learner logs it when the report arrives) to the API showing it
(the monitor's own receipt time, against the row appearing in the csv, watched every 0.02 s;
the page, polling every 0.5 s, shows it within 0.5 s of that).

  monitor_cost.py SKYSEP [EPISODES=300] [DOMAIN=118] [PAIRS=3]

The two arms alternate PAIRS times; it prints each run and the means. The figures in
docs/benchmarks.md come from it."""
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


def bare_run(skysep, work, domain, episodes, k):
    run = f"bare{k}"
    p = train(skysep, work, run, domain, episodes)
    out, _ = p.communicate()
    if p.returncode:
        raise RuntimeError(out)
    return updates_per_s(os.path.join(work, run, "episodes.csv"))


def watched_run(skysep, work, domain, episodes, k):
    """updates/s, the monitor's CPU fraction, and per-episode delays (API seen - csv seen)."""
    run = f"watched{k}"
    port = free_port()
    mon = subprocess.Popen([skysep, "monitor", "--run", run, "--http", f"127.0.0.1:{port}",
                            "--interval", "5", "--set", f"transport.domain_id={domain}",
                            "--set", f"run.out_dir={work}"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(2)
    cpu0, wall0 = cpu_s(mon.pid), time.time()
    p = train(skysep, work, run, domain, episodes)
    csv = os.path.join(work, run, "episodes.csv")
    seen_csv, received, stop = {}, {}, threading.Event()

    def watch_csv():
        # Reading a file: no load on the monitor.
        while not stop.is_set():
            try:
                n = sum(1 for _ in open(csv)) - 1
                now = time.time()
                for i in range(1, n + 1):
                    seen_csv.setdefault(i, now)
            except OSError:
                pass
            time.sleep(0.02)

    def poll_as_the_page():
        # Every 0.5 s, as the page; /metrics every 5 s, as a Prometheus scrape might.
        last, k = 0, 0
        while not stop.is_set():
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/run?id={run}&since={last}", timeout=2) as r:
                    s = json.loads(r.read())
                offset = time.time() - s["now_s"]  # the monitor's clock to wall time
                for e in s["episodes"]:
                    received.setdefault(e[0], e[6] + offset)  # e[6]: when the monitor read it
                    last = max(last, e[0])
                k += 1
                if k % 10 == 0:
                    urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=2).read()
            except (OSError, ValueError):
                pass
            time.sleep(0.5)

    threads = [threading.Thread(target=watch_csv), threading.Thread(target=poll_as_the_page)]
    for t in threads:
        t.start()
    out, _ = p.communicate()
    time.sleep(1)
    stop.set()
    for t in threads:
        t.join()
    cpu = (cpu_s(mon.pid) - cpu0) / (time.time() - wall0)
    mon.terminate()
    mon.wait()
    if p.returncode:
        raise RuntimeError(out)
    lat = sorted(received[i] - seen_csv[i] for i in seen_csv if i in received)
    return updates_per_s(csv), cpu, lat


def main(argv):
    skysep = argv[0]
    episodes = int(argv[1]) if len(argv) > 1 else 300
    domain = argv[2] if len(argv) > 2 else "118"
    pairs = int(argv[3]) if len(argv) > 3 else 3
    work = tempfile.mkdtemp(prefix="skysep_monitor_cost_")
    try:
        bare, watched, cpus, lats = [], [], [], []
        for k in range(pairs):
            bare.append(bare_run(skysep, work, domain, episodes, k))
            print(f"pair {k + 1}: without monitor {bare[-1]:.2f} updates/s", flush=True)
            u, cpu, lat = watched_run(skysep, work, domain, episodes, k)
            watched.append(u)
            cpus.append(cpu)
            lats += lat
            print(f"pair {k + 1}: with monitor --http {u:.2f} updates/s, monitor CPU {100 * cpu:.2f} %", flush=True)
        mb, mw = sum(bare) / pairs, sum(watched) / pairs
        print(f"updates/s: without {mb:.2f} (range {min(bare):.2f}-{max(bare):.2f}), with {mw:.2f} "
              f"(range {min(watched):.2f}-{max(watched):.2f}): {100 * (mw / mb - 1):+.1f} %")
        print(f"monitor CPU: mean {100 * sum(cpus) / pairs:.2f} % of one core (max {100 * max(cpus):.2f} %)")
        lats.sort()
        if lats:
            print(f"the monitor read an episode vs its row in episodes.csv: median {lats[len(lats) // 2]:+.3f} s, "
                  f"95th percentile {lats[int(0.95 * (len(lats) - 1))]:+.3f} s, max {lats[-1]:+.3f} s over "
                  f"{len(lats)} episodes (csv watched every 0.02 s); the page shows it at its next poll, "
                  f"within 0.5 s")
        return 0
    except RuntimeError as e:
        print(e)
        return 1
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
