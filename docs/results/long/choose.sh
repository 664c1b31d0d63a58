#!/usr/bin/env bash
# The validation choice of issue #43: every actor a long run kept (actors/actor-ep*.skyckpt,
# run.keep_actor_every_episodes) and its final actor flown on the validation set (seed 2000),
# the one with the fewest LoS events per aircraft-hour chosen (ties: the earlier), then only
# that one held out (seed 1000) against the MVP tuned for the profile, paired. The held-out set
# never takes part in the choice.
#   docs/results/long/choose.sh RUN_DIR [VALIDATION_EPISODES=200] [HELDOUT_EPISODES=500] [OUT]
# OUT (default RUN_DIR/choice) gets validation.csv (actor, episodes, LoS/ac-h, extra path),
# chosen.txt and heldout.txt + heldout_scenarios.csv (verify.sh recomputes the latter).
set -euo pipefail
run=$1
val=${2:-200}
held=${3:-500}
out=${4:-$run/choice}
bin=${SKYSEP:-build/skysep}
mkdir -p "$out"
profile=$(grep -o 'profile: [A-Z]*' "$run/config.txtpb" | head -1 | awk '{print tolower($2)}')
profile=${profile:-paper}
case "$profile" in
  atcenv) tuned=mvp:1800:1.1 ;;
  *) tuned=mvp:3600:1.15 ;;
esac
echo "actor,episodes,los_per_aircraft_hour,extra_path_pct" > "$out/validation.csv"
for a in "$run"/actors/actor-ep*.skyckpt "$run/actor.skyckpt"; do
  [ -f "$a" ] || continue
  eps=$(basename "$a" | grep -o '[0-9]\+' | sed 's/^0*//' || true)  # actor.skyckpt: final
  json=$("$bin" eval --policy "checkpoint:$a" --deterministic --episodes "$val" --seed 2000 \
    --json --log-level warn)
  los=$(echo "$json" | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["los_per_aircraft_hour"])')
  path=$(echo "$json" | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["extra_path_pct"])')
  echo "$a,${eps:-final},$los,$path" >> "$out/validation.csv"
  echo "choose: $a: $los LoS/ac-h on $val validation scenarios"
done
chosen=$(tail -n +2 "$out/validation.csv" | sort -t, -k3,3g -s | head -1 | cut -d, -f1)
echo "$chosen" > "$out/chosen.txt"
echo "choose: chosen on validation: $chosen; held out on $held scenarios against $tuned"
"$bin" eval --policy "$tuned,chosen=checkpoint:$chosen" --deterministic --episodes "$held" \
  --seed 1000 --scenarios-csv "$out/heldout_scenarios.csv" --log-level warn > "$out/heldout.txt"
