#!/usr/bin/env bash
# Across hosts: replay, two data-parallel learner ranks and two actors each in their own
# network namespace, joined by veth links to a bridge, every process on the multi-host DDS
# config (deploy/) with the namespaces' addresses only, started by deploy/launch.sh. Checks
# that discovery works and training completes, that the learners' all-reduce crosses the veth
# links (rank 1 meets rank 0 at its address), and that cutting one actor's link for a few
# seconds, then restoring it, loses no step record (the replay's ledger against each actor's).
#   multihost_test.sh SKYSEP_BINARY REPO_ROOT DOMAIN_ID
# Exits 77 (skipped) where network namespaces cannot be made (not root, no CAP_NET_ADMIN).
set -uo pipefail
bin="$1" root="$2" domain="$3"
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
    [[ -f "$work/state/$n.pid" ]] && kill -9 "$(cat "$work/state/$n.pid")" 2>/dev/null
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
cat > "$work/run.txtpb" <<CFG
run { run_id: "mh" out_dir: "$work/out" episodes: 120 }
transport { domain_id: $domain security_dir: "$work/ca" }
env { num_aircraft: 6 episode_steps: 40 }
actor { num_envs: 2 }
learner { batch_mode: AGENT_ROWS batch_size: 64 hidden: 32 update_every_env_steps: 1
          num_learners: 2 rendezvous_host: "${addr[learner]}" checksum_every_updates: 50 }
replay { min_size_transitions: 240 error_buffer: 2000 }
CFG
launch() {  # NODE ROLE
  ip netns exec "${nsname[$1]}" "$root/deploy/launch.sh" start --bin "$bin" --config "$work/run.txtpb" \
    --dds-config "$work/$1.xml" --state "$work/state" "$2" > /dev/null || fail "launch $1"
}
launch replay replay
launch learner learner
launch learner-1 learner:1
launch actor-0 actor:0
launch actor-1 actor:1

csv="$work/out/mh/episodes.csv"
episodes_of() { [[ -f "$csv" ]] && awk -F, -v a="$1" 'NR > 1 && $2 == a' "$csv" | wc -l || echo 0; }
for _ in $(seq 600); do [[ "$(episodes_of 1)" -ge 5 ]] && break; sleep 0.1; done
[[ "$(episodes_of 1)" -ge 5 ]] || fail "no episodes from actor 1 across namespaces within 60 s (discovery?)"
echo "discovery and training across namespaces: actor 1 has $(episodes_of 1) episodes; cutting its link for 4 s"
ip -n "$hub" link set "${veth[actor-1]}" down || fail "cut"
sleep 4
ip -n "$hub" link set "${veth[actor-1]}" up || fail "restore"
before="$(episodes_of 1)"
timeout 180 "$root/deploy/launch.sh" wait --state "$work/state" learner || fail "learner did not finish in 180 s"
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

ledger="$work/out/mh/replay_ledger.txtpb"
[[ -f "$ledger" ]] || fail "no replay ledger"
# The field `F` of the sender block for `S` in the replay's ledger.
field() { awk -v s="\"$1\"" -v f="$2:" '$1 == "sender:" { cur = $2 } cur == s && $1 == f { print $2 }' "$ledger"; }
for a in 0 1; do
  mine="$work/out/mh/actor-${a}_ledger.txtpb"
  [[ -f "$mine" ]] || fail "actor $a wrote no ledger"
  sent="$(awk '$1 == "records:" { print $2 }' "$mine")"
  got="$(field "actor-$a" records)"
  gaps="$(field "actor-$a" gaps)"; dups="$(field "actor-$a" duplicates)"
  echo "actor $a: sent $sent step records, replay stored ${got:-0}, gaps ${gaps:-0}, duplicates ${dups:-0}"
  [[ -n "$sent" && "$sent" -gt 0 && "$sent" == "${got:-0}" && "${gaps:-0}" == 0 && "${dups:-0}" == 0 ]] ||
    fail "actor $a: records lost or duplicated"
done
echo "PASSED: multi-host run over network namespaces, no step record lost across a link cut"
