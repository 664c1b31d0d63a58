#!/usr/bin/env bash
# Writes a Cyclone DDS configuration for one machine of a multi-host skysep run, from the
# template deploy/dds/multihost.xml: this machine's address, and every machine's address as a
# discovery peer (unicast only; nothing is sent to any other address).
#   deploy/dds/multihost-config.sh --self 10.0.0.2 --peers 10.0.0.1,10.0.0.2,10.0.0.3 > dds.xml
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
self="" peers=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --self) self="${2:-}"; shift 2 ;;
    --peers) peers="${2:-}"; shift 2 ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "multihost-config.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
ip_re='^[0-9]{1,3}(\.[0-9]{1,3}){3}$'
[[ "$self" =~ $ip_re ]] || { echo "multihost-config.sh: --self must be an IPv4 address, got '$self'" >&2; exit 2; }
[[ -n "$peers" ]] || { echo "multihost-config.sh: --peers is required (comma-separated addresses)" >&2; exit 2; }
IFS=, read -r -a list <<< "$peers"
found=0
for p in "${list[@]}"; do
  [[ "$p" =~ $ip_re ]] || { echo "multihost-config.sh: peer '$p' is not an IPv4 address" >&2; exit 2; }
  [[ "$p" == "$self" ]] && found=1
done
[[ $found -eq 1 ]] || list+=("$self")
awk -v self="$self" -v peers="${list[*]}" '
  /<NetworkInterface address=/ { sub(/address="[^"]*"/, "address=\"" self "\"") }
  /<Peer address=/ {
    if (!done) {
      n = split(peers, p, " ")
      for (i = 1; i <= n; ++i) printf "        <Peer address=\"%s\"/>\n", p[i]
      done = 1
    }
    next
  }
  { print }
' "$here/multihost.xml"
