#!/usr/bin/env bash
# Lost and found by DDS discovery: a run's actor is stopped (SIGSTOP) past a participant lease,
# so the others' DDS drops it, and found again when it goes on. CASE:
#   starved  the actor alone advertises a 2 s lease (its own DDS config) and is stopped 5 s: the
#            replay and the learner drop it, it keeps them; its writers send again what was not
#            acknowledged, which must be stored once (a duplicate is dropped and counted)
#   stopped  the actor is stopped 15 s, past everyone's 10 s lease: each side drops the other;
#            the actor must hold while its readers are gone (nothing sent to no one)
# Either way: every step record the actor sent is stored exactly once (the replay's ledger
# against the actor's, no gap), and no episode report is logged twice (the learner's episode
# log plus the reports it counted lost never exceed what the actor flew).
#   lease_test.sh SKYSEP_BINARY REPO_ROOT DOMAIN_ID CASE
set -uo pipefail
bin="$1" root="$2" domain="$3" case_="$4"
case "$case_" in
  starved) stop_s=5 ;;
  stopped) stop_s=15 ;;
  *) echo "unknown CASE '$case_'"; exit 2 ;;
esac
work="$(mktemp -d /tmp/skysep_lease.XXXXXX)"
state="$work/state"
fail() { echo "FAIL: $*"; for f in "$state"/*.log; do echo "== $f"; tail -n 15 "$f"; done; exit 1; }
cleanup() {
  for f in "$state"/*.pid; do [[ -f "$f" ]] && read -r pid _ < "$f" && kill -CONT "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null; done
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT

cat > "$work/run.txtpb" <<CFG
run { run_id: "lease" out_dir: "$work/out" episodes: 400 }
transport { domain_id: $domain }
env { num_aircraft: 6 episode_steps: 40 }
actor { num_envs: 2 }
learner { batch_mode: AGENT_ROWS batch_size: 64 hidden: 32 update_every_env_steps: 2 }
replay { min_size_transitions: 240 }
CFG
actor_dds=()
if [[ "$case_" == starved ]]; then
  sed 's#<ParticipantIndex>auto</ParticipantIndex>#&<LeaseDuration>2s</LeaseDuration>#' \
    "$root/deploy/dds/loopback.xml" > "$work/short-lease.xml" || fail "dds config"
  grep -q LeaseDuration "$work/short-lease.xml" || fail "no lease in the actor's DDS config"
  actor_dds=(--dds-config "$work/short-lease.xml")
fi
launch() { "$root/deploy/launch.sh" start --bin "$bin" --config "$work/run.txtpb" --state "$state" "$@" > /dev/null || fail "launch $*"; }
launch replay
launch learner
launch "${actor_dds[@]}" actor:0

csv="$work/out/lease/episodes.csv"
rows() { [[ -f "$csv" ]] && awk 'NR > 1' "$csv" | wc -l || echo 0; }
for _ in $(seq 600); do [[ "$(rows)" -ge 40 ]] && break; sleep 0.1; done
[[ "$(rows)" -ge 40 ]] || fail "no 40 episodes within 60 s"
read -r pid _ < "$state/actor-0.pid"
kill -STOP "$pid"; sleep "$stop_s"; kill -CONT "$pid"
before="$(rows)"
echo "actor stopped ${stop_s} s; $before episodes logged when it went on"
timeout 150 "$root/deploy/launch.sh" wait --state "$state" learner || fail "the learner did not finish within 150 s"
timeout 30 "$root/deploy/launch.sh" wait --state "$state" || fail "the others did not stop after the learner"
grep -q "learner done" "$state/learner.log" || fail "the learner did not finish cleanly"

out="$work/out/lease"
field() { awk -v f="$2:" '$1 == f { print $2 }' "$1"; }
sent="$(field "$out/actor-0_ledger.txtpb" records)" flown="$(field "$out/actor-0_ledger.txtpb" episodes)"
got="$(field "$out/replay_ledger.txtpb" records)" gaps="$(field "$out/replay_ledger.txtpb" gaps)"
dups="$(field "$out/replay_ledger.txtpb" duplicates)"
logged="$(rows)"
lost="$(grep -o '[0-9]* episode reports lost' "$state/learner.log" | tail -n 1 | awk '{ print $1 }')"
echo "steps: actor sent $sent records, replay stored ${got:-0} (gaps ${gaps:-0}, duplicates dropped ${dups:-0})"
echo "episodes: actor flew $flown, learner logged $logged, counted lost ${lost:-0}"
grep -h "no longer matched\|matched again\|lost on the bus\|joining the run again\|joined the run again\|sent again\|handshake" "$state"/*.log
[[ -n "$sent" && "$sent" -gt 0 && "$sent" == "${got:-0}" && "${gaps:-0}" == 0 ]] ||
  fail "step records lost or stored twice"
[[ "$((logged + ${lost:-0}))" -le "$flown" ]] || fail "more episodes logged than flown: a report logged twice"
[[ "$logged" -gt "$before" ]] || fail "no episode logged after the actor went on"
echo "PASSED: actor lost and found by discovery ($case_), every step record stored once"
