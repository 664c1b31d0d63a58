#!/usr/bin/env bash
# A soak: the all-in-one runtime (`train --transport dds`, 4 actors, 2 learner ranks) for
# SECONDS (default 7200), sampling each minute the resident memory, threads and open files of
# every process of the run (/proc). Passes when, from the 10-minute sample to the last, no
# process grows by more than 5 % in any of them (its replay table fills within the first
# minutes: replay.capacity_transitions is small), the run never stalls (after 10 minutes no
# 60 s pass without a finished episode, through to the end), the run stops cleanly, and every
# actor's step records are stored exactly once. Writes OUT/samples.csv, OUT/soak.png and OUT/verdict.txt.
#   tests/integration/soak.sh SKYSEP_BINARY REPO_ROOT DOMAIN_ID [SECONDS] [OUT]
set -uo pipefail
bin="$1" root="$2" domain="$3" secs="${4:-7200}" out="${5:-}"
work="$(mktemp -d /tmp/skysep_soak.XXXXXX)"
[[ -n "$out" ]] || out="$work/result"
mkdir -p "$out"
train_pid=""
cleanup() {
  [[ -n "$train_pid" ]] && pkill -9 -s "$train_pid" 2>/dev/null
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" | tee "$out/verdict.txt"; tail -n 30 "$work/train.log"; exit 1; }
(( secs >= 660 )) || fail "SECONDS = $secs: a soak needs at least 660 s (its first 10 minutes are the baseline)"

# A small but complete run in a session of its own (the supervisor puts each child in its own
# process group, all in its session), so everything it started is found, and killed, together.
setsid "$bin" train --transport dds --actors 4 --learners 2 --run-id soak --episodes 1000000 \
  --log-level warn --set env.num_aircraft=10 --set env.episode_steps=60 --set actor.num_envs=2 \
  --set learner.batch_mode=agent_rows --set learner.batch_size=128 --set learner.hidden=64 \
  --set learner.update_every_env_steps=4 --set replay.min_size_transitions=2000 \
  --set replay.capacity_transitions=200000 --set transport.domain_id="$domain" \
  --set run.out_dir="$work/out" > "$work/train.log" 2>&1 &
train_pid=$!
# rss_kb is the verdict's measure; its anonymous (heap, stacks) and file-backed (mapped code)
# parts are kept beside it to tell a heap's growth from code pages coming in.
echo "t_s,process,pid,rss_kb,threads,open_files,rss_anon_kb,rss_file_kb" > "$out/samples.csv"
sample() {  # T: one row per process of the run's session
  local t="$1" pid comm
  for pid in $(ps -o pid= -s "$train_pid" 2>/dev/null); do
    [[ -r "/proc/$pid/status" ]] || continue
    comm="$(cat "/proc/$pid/comm" 2>/dev/null)" || continue
    awk -v t="$t" -v c="$comm" -v p="$pid" -v f="$(ls "/proc/$pid/fd" 2>/dev/null | wc -l)" \
      '$1 == "VmRSS:" { r = $2 } $1 == "Threads:" { th = $2 } $1 == "RssAnon:" { a = $2 }
       $1 == "RssFile:" { fb = $2 } END { if (r != "") print t "," c "," p "," r "," th "," f "," a "," fb }' \
      "/proc/$pid/status" >> "$out/samples.csv"
  done
}
start=$(date +%s)
for (( t = 0; t <= secs; t += 60 )); do
  while (( $(date +%s) - start < t )); do
    kill -0 "$train_pid" 2>/dev/null || fail "the run ended by itself after $(( $(date +%s) - start )) s"
    sleep 1
  done
  sample "$t"
  echo "soak: ${t} s of ${secs}: $(awk -F, -v t="$t" '$1 == t' "$out/samples.csv" | wc -l) processes sampled"
done
kill -INT "$train_pid"
wait "$train_pid"
status=$?
[[ "$status" == 0 || "$status" == 130 ]] || fail "train exited with $status after the soak"

run="$work/out/soak"
lost=""
for ledger in "$run"/actor-*_ledger.txtpb; do
  name="$(basename "$ledger" _ledger.txtpb)"
  sent="$(awk '$1 == "records:" { print $2 }' "$ledger")"
  got="$(awk -v s="\"$name\"" '$1 == "sender:" { cur = $2 } cur == s && $1 == "records:" { print $2 }' "$run/replay_ledger.txtpb")"
  echo "$name: sent $sent, stored ${got:-0}"
  [[ -n "$sent" && "$sent" == "${got:-0}" ]] || lost+=" $name"
done
cp "$run/episodes.csv" "$out/episodes.csv" 2>/dev/null
/usr/bin/python3 - "$out" "$lost" "$secs" <<'PY'
import csv, os, sys, collections
out, lost, secs = sys.argv[1], sys.argv[2].split(), float(sys.argv[3])
rows = list(csv.DictReader(open(f"{out}/samples.csv")))
by = collections.defaultdict(dict)  # process -> t -> row (the pid of each name is fixed)
for r in rows:
    by[r["process"]][int(r["t_s"])] = r
lines, worst = [], 0.0
for name, series in sorted(by.items()):
    ts = sorted(series)
    base = [t for t in ts if t >= 600]
    if not base:
        continue
    b, e = series[base[0]], series[ts[-1]]
    growth = {k: (float(e[k]) - float(b[k])) / max(float(b[k]), 1.0) for k in ("rss_kb", "threads", "open_files")}
    worst = max(worst, *growth.values())
    lines.append(f"{name}: rss {float(b['rss_kb'])/1024:.1f} -> {float(e['rss_kb'])/1024:.1f} MB ({growth['rss_kb']:+.1%}), "
                 f"threads {b['threads']} -> {e['threads']}, open files {b['open_files']} -> {e['open_files']}")
# Progress: episodes.csv's wall_s counts from the learner's start, a second or two after the
# soak's; the gap to the end is measured against the soak's length.
walls = []
if os.path.exists(f"{out}/episodes.csv"):
    walls = sorted(float(r["wall_s"]) for r in csv.DictReader(open(f"{out}/episodes.csv")))
late = [w for w in walls if w >= 600]
gap = max([b - a for a, b in zip(late, late[1:])] + [secs - late[-1] if late else secs])
stalled = not late or gap > 60
lines.append(f"episodes: {len(walls)}, {len(late)} after 10 min; the longest wait for one after 10 min "
             f"{gap:.1f} s (limit 60 s)")
ok = worst <= 0.05 and not lost and not stalled
verdict = ("PASSED" if ok else "FAIL") + f": largest growth after 10 min {worst:+.1%} (limit +5 %)" + \
    ("; the run stalled" if stalled else "; no stall") + \
    (f"; records lost or duplicated: {' '.join(lost)}" if lost else "; every actor's records stored once")
open(f"{out}/verdict.txt", "w").write("\n".join(lines + [verdict]) + "\n")
print("\n".join(lines + [verdict]))
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    keys = ["rss_kb", "rss_anon_kb", "threads", "open_files"]
    labels = ["resident memory (MB)", "of which anonymous (MB)", "threads", "open files"]
    if "rss_anon_kb" not in rows[0]:  # samples from before the column was kept
        del keys[1], labels[1]
    fig, axes = plt.subplots(len(keys), 1, figsize=(9, 3 * len(keys)), sharex=True)
    for name, series in sorted(by.items()):
        ts = sorted(series)
        for ax, k in zip(axes, keys):
            scale = 1 / 1024 if k.endswith("_kb") else 1
            ax.plot([t / 60 for t in ts], [float(series[t][k]) * scale for t in ts], label=name)
    for ax, label in zip(axes, labels):
        ax.set_ylabel(label)
        ax.axvline(10, color="grey", lw=0.8, ls="--")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("minutes (dashed: the 10-minute baseline)")
    axes[0].legend(fontsize=7, ncol=4, loc="lower right")
    fig.tight_layout()
    fig.savefig(f"{out}/soak.png", dpi=110)
except ImportError:
    print("no matplotlib: soak.png not drawn")
sys.exit(0 if ok else 1)
PY
