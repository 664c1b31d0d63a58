#!/usr/bin/env bash
# Time to beat the tuned MVP (#44): trains each seed with PROTOCOL in one process (keeping the
# actor every run.keep_actor_every_episodes episodes), then evaluates its kept actors in order,
# and the last one, against the MVP tuned at 20 aircraft (mvp:3600:1.15, paper profile) on the
# held-out scenarios (seed 1000, 500 of them), paired: the time to beat is the training wall time
# (episodes.csv's wall_s, from the start of `skysep train`) at which the first actor whose paired
# LoS-per-aircraft-hour interval lies below zero was kept. Evaluation time is not counted.
#   docs/results/beat-mvp/time_to_beat.sh OUT PROTOCOL SEED...
# Rows: OUT/rows.csv (one per actor evaluated), OUT/seeds.csv (one per seed), OUT/eval/*.json.
# With ALL=1 every kept actor is evaluated (the whole curve, and the time at which one also has
# no more extra path: "dominates"); by default those after the first that beats are skipped.
# Runs already trained and actors already evaluated are kept: a rerun only adds.
# SKYSEP_BIN names the binary (default build/skysep); EPISODES the held-out scenarios (500).
# Evaluations run on one LibTorch thread (runtime.torch_threads = 1): the same numbers, and on a
# busy 2-core machine several times faster than two threads that wait for each other.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
[ $# -ge 3 ] || { echo "usage: $0 OUT PROTOCOL SEED..." >&2; exit 2; }
out="$1" protocol="$2"
shift 2
bin="${SKYSEP_BIN:-$root/build/skysep}"
held="${EPISODES:-500}"
mvp="mvp:3600:1.15"
mkdir -p "$out/eval"
rows="$out/rows.csv"
[ -f "$rows" ] || echo "seed,actor,episodes,train_wall_s,los_diff,los_lo,los_hi,path_diff,path_lo,path_hi,beats" > "$rows"
echo "seed,train_s,beat_episodes,beat_wall_s,dominate_episodes,dominate_wall_s,last_los_diff,last_los_hi" > "$out/seeds.csv.new"

# paired FIELD of JSON: "mean lo hi" of the policy's paired difference to the MVP.
paired() {
  /usr/bin/python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
p = [x for x in d["paired"] if x["measure"] == sys.argv[2]][0]
print(p["mean_diff"], p["ci95"][0], p["ci95"][1])' "$1" "$2"
}

for seed in "$@"; do
  run="s$seed"
  if [ ! -f "$out/$run/actor.skyckpt" ]; then
    echo "time_to_beat: training seed $seed ($protocol) into $out/$run"
    start=$(date +%s.%N)
    "$bin" train --config "$protocol" --transport inproc --seed "$seed" --run-id "$run" \
      --set run.out_dir="$out" --log-level warn
    echo "time_to_beat: seed $seed trained in $(/usr/bin/python3 -c "print(round($(date +%s.%N) - $start))") s"
  fi
  train_s=$(tail -n 1 "$out/$run/episodes.csv" | awk -F, '{print $NF}')
  actors=$(ls "$out/$run/actors/" 2>/dev/null | sort)
  beat_ep="" beat_wall="" dom_ep="" dom_wall="" last=""
  for a in $actors "last"; do
    if [ "$a" = last ]; then
      file="$out/$run/actor.skyckpt"
      ep=$(tail -n 1 "$out/$run/episodes.csv" | cut -d, -f1)
    else
      file="$out/$run/actors/$a"
      ep=$((10#$(echo "$a" | sed 's/actor-ep\([0-9]*\).skyckpt/\1/')))
    fi
    # After the first that beats: only the last (unless ALL=1).
    [ -n "$beat_ep" ] && [ "$a" != last ] && [ "${ALL:-0}" != 1 ] && continue
    json="$out/eval/$run-ep$ep.json"
    [ -f "$json" ] || "$bin" eval --policy "$mvp,checkpoint:$file" --episodes "$held" --seed 1000 \
      --deterministic --json --log-level warn --set runtime.torch_threads=1 > "$json"
    wall=$(awk -F, -v e="$ep" '$1 == e {w = $NF} END {print w}' "$out/$run/episodes.csv")
    read -r ld ll lh <<< "$(paired "$json" los_per_aircraft_hour)"
    read -r pd pl ph <<< "$(paired "$json" extra_path_pct)"
    beats=$(/usr/bin/python3 -c "print(int($lh < 0))")
    grep -q "^$seed,$a," "$rows" || echo "$seed,$a,$ep,$wall,$ld,$ll,$lh,$pd,$pl,$ph,$beats" >> "$rows"
    echo "time_to_beat: seed $seed, $a ($ep episodes, ${wall} s): LoS/ac-h $ld [$ll, $lh], extra path $pd [$pl, $ph] against $mvp"
    if [ "$beats" = 1 ] && [ -z "$beat_ep" ] && [ "$a" != last ]; then beat_ep=$ep beat_wall=$wall; fi
    dominates=$(/usr/bin/python3 -c "print(int($lh < 0 and $ph <= 0))")
    if [ "$dominates" = 1 ] && [ -z "$dom_ep" ] && [ "$a" != last ]; then dom_ep=$ep dom_wall=$wall; fi
    [ "$a" = last ] && last="$ld,$lh"
  done
  echo "$seed,$train_s,${beat_ep:-none},${beat_wall:-none},${dom_ep:-none},${dom_wall:-none},$last" >> "$out/seeds.csv.new"
done
mv "$out/seeds.csv.new" "$out/seeds.csv"
/usr/bin/python3 - "$out/seeds.csv" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
for key, what in [("beat", "beat the tuned MVP on LoS"),
                  ("dominate", "also had no more extra path (kept actors only)")]:
    t = [float(r[f"{key}_wall_s"]) for r in rows if r[f"{key}_wall_s"] != "none"]
    print(f"time_to_beat: {len(t)} of {len(rows)} seeds {what}", end="")
    if t:
        print(f"; median {statistics.median(t) / 60:.1f} min, worst {max(t) / 60:.1f} min"
              + ("" if len(t) == len(rows) else " (of those that did)"))
    else:
        print()
PY
