#!/usr/bin/env bash
# Stop the single-node SLURM cluster started by .ci/slurm-up.sh: cancel its jobs, then
# stop each daemon by the PID recorded in STATE_DIR/pids (slurmd, slurmctld, slurmdbd,
# MariaDB, munged, in that order): SIGTERM, up to 10 s, then SIGKILL. A PID is signalled
# only while its process still has the expected name, so a reused PID is left alone.
# Nothing is stopped by name.
#
#   bash .ci/slurm-down.sh [STATE_DIR]    # default: $SPH_SLURM_DIR or /tmp/sph-slurm
set -uo pipefail

STATE="${1:-${SPH_SLURM_DIR:-/tmp/sph-slurm}}"
export PATH="$PATH:/usr/sbin:/sbin"
say() { echo "slurm-down: $*" >&2; }
[ -d "$STATE/pids" ] || { say "nothing to stop in $STATE"; exit 0; }

# Cancel what is still queued or running on this cluster, so no job step outlives it.
if [ -f "$STATE/slurm.conf" ] && [ -s "$STATE/pids/slurmctld.pid" ] \
    && kill -0 "$(cat "$STATE/pids/slurmctld.pid")" 2>/dev/null; then
    export SLURM_CONF="$STATE/slurm.conf"
    if [ -n "$(timeout 10 squeue -h -t pending,running,completing,suspended -o %i 2>/dev/null)" ]; then
        timeout 10 scancel --full --user="$(id -un)" 2>/dev/null || true
        for _ in $(seq 50); do
            [ -z "$(timeout 5 squeue -h -t running,completing,pending -o %i 2>/dev/null)" ] && break
            sleep 0.2
        done
    fi
fi

status=0
stop() {  # stop NAME: the daemon whose PID is in $STATE/pids/NAME.pid
    local name="$1" pidfile="$STATE/pids/$1.pid" pid comm
    [ -s "$pidfile" ] || return 0
    pid="$(cat "$pidfile")"
    case "$pid" in ''|*[!0-9]*) say "bad pid file $pidfile"; rm -f "$pidfile"; return 0;; esac
    if ! kill -0 "$pid" 2>/dev/null; then rm -f "$pidfile"; return 0; fi
    comm="$(cat "/proc/$pid/comm" 2>/dev/null || true)"
    if [ "$comm" != "$name" ]; then
        say "pid $pid is now '$comm', not $name: left alone"
        rm -f "$pidfile"; return 0
    fi
    local t0=$SECONDS
    kill -TERM "$pid" 2>/dev/null
    for _ in $(seq 100); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
    done
    if kill -0 "$pid" 2>/dev/null; then
        say "$name (pid $pid) ignored SIGTERM for 10 s: SIGKILL"
        kill -KILL "$pid" 2>/dev/null
        sleep 0.2
    fi
    if kill -0 "$pid" 2>/dev/null; then
        say "$name (pid $pid) is still running"; status=1
    else
        say "stopped $name (pid $pid, $((SECONDS - t0)) s)"; rm -f "$pidfile"
    fi
}
for d in slurmd slurmctld slurmdbd mariadbd munged; do stop "$d"; done

# MariaDB's data (about 100 MB) is of no use once it is stopped; the logs stay.
[ "$status" = 0 ] && rm -rf "$STATE/mysql"

# The config slurm-up.sh installed for this state dir (and only that one) goes too.
conf="$(cat "$STATE/installed-conf" 2>/dev/null || true)"
if [ -n "$conf" ] && [ -f "$conf" ] && grep -qF "written by sph-diffusion .ci/slurm-up.sh (state: $STATE)" "$conf"; then
    rm -f "$conf" "$STATE/installed-conf"
fi
exit $status
