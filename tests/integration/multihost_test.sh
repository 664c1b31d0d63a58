#!/usr/bin/env bash
# Across hosts: replay, two data-parallel learner ranks and two actors each in their own
# network namespace, joined by veth links to a bridge, every process on the multi-host DDS
# config (deploy/) with the namespaces' addresses only, started by deploy/launch.sh. Checks
# that discovery works and training completes, that the learners' all-reduce crosses the veth
# links (rank 1 meets rank 0 over the bus), and that under a network fault no step record is
# lost or stored twice (the replay's ledger against each actor's). CASE, once discovery works:
#   cut                a 4 s cut of actor 1's link (default)
#   loss5, loss20      5 % / 20 % of the packets each namespace receives dropped, to the end
#   partition-actor    actor 1's namespace drops everything for 30 s, then heals
#   partition-learner  learner rank 1's does, past learner.collective_timeout_s (10 s): rank 0
#                      stops with a checkpoint naming rank 1; the run then resumes and completes
# Faults are nftables rules in the namespaces (the kernel here has no sch_netem, so no delay
# case). Prints the episodes per second in the 20 s before the fault and under it (from the
# fault to its healing; for partition-learner, to the resumed run's first episode), for
# docs/benchmarks.md.
#   multihost_test.sh SKYSEP_BINARY REPO_ROOT DOMAIN_ID [CASE]
# Exits 77 (skipped) where network namespaces cannot be made (not root, no CAP_NET_ADMIN) or,
# for the nftables cases, where nft is missing.
set -uo pipefail
bin="$1" root="$2" domain="$3" case_="${4:-cut}"
case "$case_" in
  cut|loss5|loss20|partition-actor|partition-learner) ;;
  *) echo "unknown CASE '$case_'"; exit 2 ;;
esac
if [[ "$case_" != cut ]] && ! command -v nft > /dev/null; then
  echo "SKIPPED: CASE $case_ needs nftables (nft; deploy/install-deps.sh --test installs it)"
  exit 77
fi
tag="sk$$"
work="$(mktemp -d /tmp/skysep_multihost.XXXXXX)"
hub="${tag}hub"
nodes=(replay learner actor-0 actor-1 learner-1)
declare -A addr=([replay]=10.231.7.1 [learner]=10.231.7.2 [actor-0]=10.231.7.3 [actor-1]=10.231.7.4
                 [learner-1]=10.231.7.5)
declare -A nsname veth
for i in "${!nodes[@]}"; do nsname[${nodes[$i]}]="${tag}n$i"; veth[${nodes[$i]}]="${tag}v$i"; done

fail() { echo "FAIL: $*"; for f in "$work"/state/*.log; do echo "== $f"; tail -n 20 "$f"; done; exit 1; }
cleanup() {
  for n in "${nodes[@]}"; do
    # A pid file holds "PID START" (deploy/launch.sh).
    [[ -f "$work/state/$n.pid" ]] && read -r pid _ < "$work/state/$n.pid" && kill -9 "$pid" 2>/dev/null
    ip netns del "${nsname[$n]}" 2>/dev/null
  done
  ip netns del "$hub" 2>/dev/null
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT

if [[ $EUID -ne 0 ]] || ! ip netns add "$hub" 2>/dev/null; then
  echo "SKIPPED: network namespaces need root with CAP_NET_ADMIN (ip netns add failed)"
  exit 77
fi
ip -n "$hub" link add br0 type bridge && ip -n "$hub" link set br0 up || fail "bridge"
ip -n "$hub" link set lo up
# The same address pool in every namespace set is safe: namespaces are isolated from the host.
peers=""
for n in "${nodes[@]}"; do
  ns="${nsname[$n]}" v="${veth[$n]}"
  ip netns add "$ns" || fail "netns $ns"
  ip link add "$v" type veth peer name sk0 netns "$ns" || fail "veth $v"
  ip link set "$v" netns "$hub" && ip -n "$hub" link set "$v" master br0 && ip -n "$hub" link set "$v" up || fail "link $v"
  ip -n "$ns" addr add "${addr[$n]}/24" dev sk0 && ip -n "$ns" link set sk0 up && ip -n "$ns" link set lo up || fail "address $n"
  peers+="${peers:+,}${addr[$n]}"
done
mkdir -p "$work/state" "$work/out"
for n in "${nodes[@]}"; do
  "$root/deploy/dds/multihost-config.sh" --self "${addr[$n]}" --peers "$peers" > "$work/$n.xml" || fail "dds config"
done

# A lab's CA and identities, as docs/security.md sets up several machines (here shared by the
# namespaces' processes through the filesystem).
bash "$root/deploy/security/make-credentials.sh" "$work/ca" --domain "$domain" || fail "credentials"
timeout=120 episodes=120
[[ "$case_" == partition-learner ]] && timeout=10
[[ "$case_" != cut ]] && episodes=200  # so the run is still going when a long fault ends
cat > "$work/run.txtpb" <<CFG
run { run_id: "mh" out_dir: "$work/out" episodes: $episodes }
transport { domain_id: $domain security_dir: "$work/ca" }
env { num_aircraft: 6 episode_steps: 40 }
actor { num_envs: 2 }
learner { batch_mode: AGENT_ROWS batch_size: 64 hidden: 32 update_every_env_steps: 1
          num_learners: 2 checksum_every_updates: 50 collective_timeout_s: $timeout }
replay { min_size_transitions: 240 error_buffer: 2000 }
CFG
launch() {  # NODE ROLE
  ip netns exec "${nsname[$1]}" "$root/deploy/launch.sh" start --bin "$bin" --config "$work/run.txtpb" \
    --dds-config "$work/$1.xml" --state "$work/state" "$2" > /dev/null || fail "launch $1"
}
start_all() {  # [+resume]
  launch replay "replay$1"
  launch learner "learner$1"
  launch learner-1 "learner:1$1"
  launch actor-0 actor:0
  launch actor-1 actor:1
}
start_all ""

csv="$work/out/mh/episodes.csv"
episodes() { [[ -f "$csv" ]] && awk 'NR > 1' "$csv" | wc -l || echo 0; }
episodes_of() { [[ -f "$csv" ]] && awk -F, -v a="$1" 'NR > 1 && $2 == a' "$csv" | wc -l || echo 0; }
for _ in $(seq 600); do [[ "$(episodes_of 1)" -ge 5 ]] && break; sleep 0.1; done
[[ "$(episodes_of 1)" -ge 5 ]] || fail "no episodes from actor 1 across namespaces within 60 s (discovery?)"
echo "discovery and training across namespaces: actor 1 has $(episodes_of 1) episodes; fault: $case_"

# nftables in one node's namespace: drop a share (percent) of what it receives, or all it
# sends and receives; heal removes it.
drop_share() { ip netns exec "${nsname[$1]}" nft -f - <<NFT || fail "nft in $1"
table inet chaos {
  chain in { type filter hook input priority 0; numgen random mod 100 < $2 drop; }
}
NFT
}
partition() { ip netns exec "${nsname[$1]}" nft -f - <<NFT || fail "nft in $1"
table inet chaos {
  chain in { type filter hook input priority 0; iifname "sk0" drop; }
  chain out { type filter hook output priority 0; oifname "sk0" drop; }
}
NFT
}
heal() { ip netns exec "${nsname[$1]}" nft delete table inet chaos || fail "heal $1"; }

# Episodes per second over a window, before the fault (the baseline) and under it.
rate() { python3 -c "print(f'{$1 / $2:.2f}')"; }
b0="$(episodes)"; sleep 20; base=$(( $(episodes) - b0 ))
echo "throughput before the fault: $base episodes in 20 s ($(rate "$base" 20)/s)"
t0="$(date +%s)" e0="$(episodes)"
case "$case_" in
  cut)
    ip -n "$hub" link set "${veth[actor-1]}" down || fail "cut"
    sleep 4
    ip -n "$hub" link set "${veth[actor-1]}" up || fail "restore" ;;
  loss5|loss20)
    for n in "${nodes[@]}"; do drop_share "$n" "${case_#loss}"; done
    sleep 60
    for n in "${nodes[@]}"; do heal "$n"; done ;;
  partition-actor)
    partition actor-1; sleep 30; heal actor-1 ;;
  partition-learner)
    partition learner-1
    # Rank 0's next all-reduce times out: it writes a checkpoint and exits naming rank 1.
    timeout 90 "$root/deploy/launch.sh" wait --state "$work/state" learner ||
      fail "rank 0 did not stop within 90 s of losing rank 1"
    heal learner-1
    grep -q "the learner group lost rank 1" "$work/state/learner.log" || fail "rank 0 did not name the lost rank"
    grep -q "checkpoint written at update" "$work/state/learner.log" || fail "rank 0 wrote no checkpoint"
    echo "rank 0: the learner group lost rank 1; $(grep -o 'checkpoint written at update [0-9]*' "$work/state/learner.log")"
    "$root/deploy/launch.sh" stop --state "$work/state" > /dev/null
    timeout 60 "$root/deploy/launch.sh" wait --state "$work/state" || fail "the others did not stop"
    # The first session's ledgers and logs (a restart rewrites both).
    mkdir -p "$work/session1" && cp "$work"/out/mh/*_ledger.txtpb "$work"/state/*.log "$work/session1/" ||
      fail "no ledgers of the first session"
    start_all "+resume"
    # Until the resumed run has its first episode.
    for _ in $(seq 600); do [[ "$(episodes)" -gt "$e0" ]] && break; sleep 0.1; done ;;
esac
t1="$(date +%s)" e1="$(episodes)"
echo "throughput under the fault ($case_): $((e1 - e0)) episodes in $((t1 - t0)) s ($(rate "$((e1 - e0))" "$((t1 - t0))")/s)"
before="$(episodes_of 1)"
finish=240
timeout "$finish" "$root/deploy/launch.sh" wait --state "$work/state" learner || fail "learner did not finish in $finish s"
timeout 30 "$root/deploy/launch.sh" wait --state "$work/state" || fail "processes did not stop after the learner"
grep -q "learner done" "$work/state/learner.log" || fail "learner did not finish cleanly"
grep -q "done: rank 1" "$work/state/learner-1.log" || fail "learner rank 1 did not finish cleanly"
grep -q "the learner group stops: rank 0 logged" "$work/state/learner-1.log" || fail "learner rank 1 did not stop with rank 0"
# Rank 1 sends little over DDS (batch requests, status): its bytes out are the all-reduce's.
sent_mb="$(ip -n "${nsname[learner-1]}" -s -j link show sk0 | python3 -c 'import json,sys; print(json.load(sys.stdin)[0]["stats64"]["tx"]["bytes"] // 1000000)')"
echo "learner rank 1 sent ${sent_mb} MB across its veth link; $(grep -o 'done: rank 1: [0-9]* updates' "$work/state/learner-1.log")"
[[ "$sent_mb" -ge 2 ]] || fail "learner rank 1 sent only ${sent_mb} MB: the all-reduce did not cross the link"
after="$(episodes_of 1)"
[[ "$after" -gt "$before" ]] || fail "actor 1 sent no episodes after its link came back ($before then $after)"

# Every step record each actor sent in a session, stored once by that session's replay.
check_ledgers() {  # DIR
  local ledger="$1/replay_ledger.txtpb"
  [[ -f "$ledger" ]] || fail "no replay ledger in $1"
  for a in 0 1; do
    local mine="$1/actor-${a}_ledger.txtpb"
    [[ -f "$mine" ]] || fail "actor $a wrote no ledger in $1"
    local sent got gaps dups
    sent="$(awk '$1 == "records:" { print $2 }' "$mine")"
    # The field of the sender block for actor-$a in the replay's ledger.
    field() { awk -v s="\"actor-$a\"" -v f="$1:" '$1 == "sender:" { cur = $2 } cur == s && $1 == f { print $2 }' "$ledger"; }
    got="$(field records)" gaps="$(field gaps)" dups="$(field duplicates)"
    echo "actor $a ($(basename "$1")): sent $sent step records, replay stored ${got:-0}, gaps ${gaps:-0}, duplicates ${dups:-0}"
    [[ -n "$sent" && "$sent" -gt 0 && "$sent" == "${got:-0}" && "${gaps:-0}" == 0 && "${dups:-0}" == 0 ]] ||
      fail "actor $a: records lost or duplicated"
  done
}
[[ -d "$work/session1" ]] && check_ledgers "$work/session1"
check_ledgers "$work/out/mh"
echo "PASSED: multi-host run over network namespaces, fault '$case_', no step record lost or duplicated"
