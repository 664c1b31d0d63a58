#!/usr/bin/env bash
# Starts skysep processes of one run on this machine, in the background, each with its own log
# and pid file; or stops them. Run it on every machine of a multi-host run with the same run
# config and that machine's DDS config (deploy/dds/multihost-config.sh writes one).
#
#   deploy/launch.sh start --config run.txtpb [--dds-config dds.xml] [--state DIR] ROLE...
#   deploy/launch.sh wait  [--state DIR] [ROLE]      # until ROLE (default: all) exits
#   deploy/launch.sh stop  [--state DIR]             # SIGTERM: clean stop, final checkpoint
#   deploy/launch.sh status [--state DIR]
#
# ROLE: replay | replay+resume | learner | learner+resume | learner:R | learner:R+resume |
# actor:ID (ID: a number unique in the run). learner:R is rank R of learner.num_learners
# data-parallel learners (learner = rank 0, which alone needs the run directory; the others
# meet it over the run's bus). The +resume roles continue from the run directory's
# checkpoint and replay table.
# --state DIR (default ./skysep-node) holds ROLE.log and ROLE.pid. --bin PATH picks the skysep
# binary (default: build/skysep next to this script's repository, else skysep on PATH).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
die() { echo "launch.sh: $*" >&2; exit 2; }

cmd="${1:-}"; [[ -n "$cmd" ]] || die "a command is required: start, wait, stop or status (see the header of $0)"
shift
config="" dds="" state="./skysep-node" bin="" roles=() extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --config) config="${2:-}"; shift 2 ;;
    --dds-config) dds="${2:-}"; shift 2 ;;
    --state) state="${2:-}"; shift 2 ;;
    --bin) bin="${2:-}"; shift 2 ;;
    --set) extra+=(--set "${2:-}"); shift 2 ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    -*) die "unknown option '$1'" ;;
    *) roles+=("$1"); shift ;;
  esac
done
if [[ -z "$bin" ]]; then
  if [[ -x "$here/../build/skysep" ]]; then bin="$here/../build/skysep"; else bin="$(command -v skysep || true)"; fi
fi

# A process's start time (clock ticks since boot, /proc/PID/stat field 22): with the pid, it
# names one process; a recycled pid has another.
started_at() { awk '{print $22}' "/proc/$1/stat" 2>/dev/null; }

# Running, the very process started (not a later one that got its recycled pid), and not a
# zombie that nobody has reaped yet. A pid file holds "PID START".
alive() {
  [[ -f "$1" ]] || return 1
  local pid start; read -r pid start < "$1" || true
  [[ "$pid" =~ ^[0-9]+$ ]] || return 1
  kill -0 "$pid" 2>/dev/null || return 1
  [[ -z "$start" || "$(started_at "$pid")" == "$start" ]] || return 1
  [[ "$(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null)" != "Z" ]]
}
pid_of() { local pid; read -r pid _ < "$1"; echo "$pid"; }

case "$cmd" in
  start)
    [[ -x "$bin" ]] || die "no skysep binary (build it with deploy/build.sh, or pass --bin PATH)"
    [[ -f "$config" ]] || die "--config must name the run's config file, got '${config}'"
    [[ -z "$dds" || -f "$dds" ]] || die "--dds-config: no such file '$dds'"
    [[ ${#roles[@]} -gt 0 ]] || die "name at least one role: replay, learner, actor:ID"
    mkdir -p "$state"
    for role in "${roles[@]}"; do
      case "$role" in
        replay) args=(replay) ;;
        learner) args=(learner) ;;
        learner+resume) args=(learner --resume) ;;
        learner:[0-9]*+resume) r="${role#learner:}"; args=(learner --rank "${r%+resume}" --resume) ;;
        learner:[0-9]*) args=(learner --rank "${role#learner:}") ;;
        replay+resume) args=(replay --resume) ;;
        actor:[0-9]*) args=(actor --actor-id "${role#actor:}") ;;
        *) die "unknown role '$role' (replay, replay+resume, learner, learner+resume, learner:R, learner:R+resume, actor:ID)" ;;
      esac
      name="${role%%+*}"; name="${name/:/-}"
      alive "$state/$name.pid" && die "$name is already running (pid $(pid_of "$state/$name.pid"))"
      set -- "${args[@]}" --config "$config" "${extra[@]}"
      [[ -n "$dds" ]] && set -- "$@" --set "transport.dds_config_file=$(realpath "$dds")"
      nohup "$bin" "$@" > "$state/$name.log" 2>&1 < /dev/null &
      echo "$! $(started_at $!)" > "$state/$name.pid"
      echo "started $name (pid $!), log $state/$name.log"
    done
    ;;
  wait)
    want="${roles[0]:-}"
    for f in "$state"/*.pid; do
      [[ -e "$f" ]] || die "nothing started in '$state'"
      n="$(basename "$f" .pid)"
      [[ -z "$want" || "$n" == "${want/:/-}" ]] || continue
      while alive "$f"; do sleep 0.2; done
    done
    ;;
  stop)
    for f in "$state"/*.pid; do
      [[ -e "$f" ]] || continue
      alive "$f" && kill -TERM "$(pid_of "$f")" && echo "stopping $(basename "$f" .pid)"
    done
    ;;
  status)
    for f in "$state"/*.pid; do
      [[ -e "$f" ]] || { echo "nothing started in '$state'"; break; }
      n="$(basename "$f" .pid)"
      if alive "$f"; then echo "$n: running (pid $(pid_of "$f"))"; else echo "$n: exited"; fi
    done
    ;;
  *) die "unknown command '$cmd' (start, wait, stop, status)" ;;
esac
