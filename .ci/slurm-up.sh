#!/usr/bin/env bash
# Start a real single-node SLURM cluster on this machine, as root, without systemd:
# munged (as the munge user, on a private socket), optionally MariaDB + slurmdbd, then
# slurmctld and slurmd on 127.0.0.1, every file under one state directory except the
# config, which goes to /etc/slurm/slurm.conf (see below). Installs Debian's slurm-wlm and
# munge (and slurmdbd, mariadb-server) first when they are missing. Waits until the node
# is idle. Templates: .ci/slurm/*.conf.in. Used by tests/test_slurm.py; docs/cluster.md.
#
#   bash .ci/slurm-up.sh [STATE_DIR]      # default: $SPH_SLURM_DIR or /tmp/sph-slurm
#   . STATE_DIR/env                       # exports SLURM_CONF for sbatch/squeue/snakemake
#   bash .ci/slurm-down.sh [STATE_DIR]    # stops every daemon by the PID recorded here
#
# Environment:
#   SPH_SLURM_ACCOUNTING  none (default: no database; the Snakemake plugin then needs
#                         --slurm-status-command squeue) or slurmdbd (a private MariaDB
#                         and slurmdbd, started by hand too, so that sacct works)
#   SPH_SLURM_NODE        node name (default sphnode; slurmd is started with -N)
#   SPH_SLURM_PORT        slurmctld port (default 6817; slurmd gets +1, slurmdbd +2)
#   SPH_SLURM_TIMEOUT     seconds to wait for each daemon and for the node (default 60)
# Keep STATE_DIR short (unix socket paths are limited to about 100 characters).
#
# Exit status: 0 the node is idle; 1 a daemon failed (the logs' tails are printed, and
# what had been started is stopped again); 3 SLURM cannot be started here: not root,
# missing packages and no apt-get, a slurm.conf of the machine's own, another cluster of
# this script still running, or a port in use.
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
STATE="${1:-${SPH_SLURM_DIR:-/tmp/sph-slurm}}"
ACCOUNTING="${SPH_SLURM_ACCOUNTING:-none}"
NODE="${SPH_SLURM_NODE:-sphnode}"
PORT="${SPH_SLURM_PORT:-6817}"
TIMEOUT="${SPH_SLURM_TIMEOUT:-60}"
t0=$(date +%s.%N)

say() { echo "slurm-up: $*" >&2; }
cannot() { say "cannot start SLURM here: $*"; exit 3; }
elapsed() { python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$t0" "$(date +%s.%N)"; }

started=0   # set once daemons may exist: any exit before success stops them again
ok=0
on_exit() {
    if [ "$started" = 1 ] && [ "$ok" = 0 ]; then
        bash "$here/slurm-down.sh" "$STATE" >&2 || true
    fi
}
trap on_exit EXIT

fail() {
    say "FAILED: $*"
    for f in "$STATE"/log/*.log; do
        [ -f "$f" ] || continue
        echo "----- tail of $f" >&2
        tail -n 25 "$f" >&2 || true
    done
    exit 1
}

case "$ACCOUNTING" in none|slurmdbd) ;; *) cannot "SPH_SLURM_ACCOUNTING must be none or slurmdbd, not '$ACCOUNTING'";; esac
[ "$(id -u)" = 0 ] || cannot "it needs root (daemons as root, apt-get install)"
case "$STATE" in /*) ;; *) STATE="$(pwd)/$STATE";; esac

# ---------------------------------------------------------------- packages
need_cmds=(munged munge unmunge slurmctld slurmd sinfo squeue sbatch scontrol)
pkgs=(slurm-wlm munge)
if [ "$ACCOUNTING" = slurmdbd ]; then
    need_cmds+=(slurmdbd mariadbd mariadb-install-db sacctmgr)
    pkgs+=(slurmdbd mariadb-server)
fi
missing=()
for c in "${need_cmds[@]}"; do
    command -v "$c" >/dev/null 2>&1 || [ -x "/usr/sbin/$c" ] || missing+=("$c")
done
if [ "${#missing[@]}" -gt 0 ]; then
    command -v apt-get >/dev/null 2>&1 || cannot "missing ${missing[*]} and no apt-get to install ${pkgs[*]}"
    say "installing ${pkgs[*]} (missing: ${missing[*]})"
    export DEBIAN_FRONTEND=noninteractive
    apt_install() { apt-get install -y -q --no-install-recommends "${pkgs[@]}" >"${TMPDIR:-/tmp}/sph-slurm-apt.log" 2>&1; }
    if ! apt_install; then
        apt-get update -q >/dev/null 2>&1 || true
        apt_install || { tail -n 20 "${TMPDIR:-/tmp}/sph-slurm-apt.log" >&2; cannot "apt-get install ${pkgs[*]} failed"; }
    fi
    say "installed in $(elapsed) s"
fi
export PATH="$PATH:/usr/sbin:/sbin"
id munge >/dev/null 2>&1 || cannot "no 'munge' user (the munge package creates it)"

SITE_CONF=/etc/slurm/slurm.conf
MARK="# written by sph-diffusion .ci/slurm-up.sh"
if [ -e "$SITE_CONF" ] && ! grep -qF "$MARK" "$SITE_CONF"; then
    cannot "$SITE_CONF exists and was not written by this script: this machine has a SLURM of its own"
fi
# One cluster per machine (one /etc/slurm/slurm.conf, one set of ports): another state
# dir's cluster that is still running is left alone.
other="$(sed -n 's/^# written by sph-diffusion .ci\/slurm-up.sh (state: \(.*\))$/\1/p' "$SITE_CONF" 2>/dev/null | head -n 1 || true)"
if [ -n "$other" ] && [ "$other" != "$STATE" ]; then
    for f in "$other"/pids/*.pid; do
        if [ -s "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null; then
            cannot "another cluster of this script is running (state $other): bash .ci/slurm-down.sh $other"
        fi
    done
fi

# ---------------------------------------------------------------- a clean state dir
bash "$here/slurm-down.sh" "$STATE" >/dev/null 2>&1 || true
for p in "$PORT" $((PORT + 1)) $((PORT + 2)); do
    if (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then
        cannot "port $p on 127.0.0.1 is in use (another SLURM?); set SPH_SLURM_PORT"
    fi
done
rm -rf "$STATE"
started=1
mkdir -p "$STATE"/{pids,log,ctld,slurmd,munge}
chmod 755 "$STATE"
chown munge:munge "$STATE/munge"
chmod 755 "$STATE/munge"   # the socket must be reachable; the key itself is 0600

wait_for() {  # wait_for WHAT COMMAND...: retry COMMAND for up to $TIMEOUT s
    local what="$1"; shift
    local end=$(( $(date +%s) + TIMEOUT ))
    until "$@" >/dev/null 2>&1; do
        [ "$(date +%s)" -lt "$end" ] || fail "$what not reached within $TIMEOUT s"
        sleep 0.2
    done
}
pid_alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

# ---------------------------------------------------------------- munged
MSOCK="$STATE/munge/munge.socket"
dd if=/dev/urandom of="$STATE/munge/munge.key" bs=1024 count=1 status=none
chown munge:munge "$STATE/munge/munge.key"
chmod 600 "$STATE/munge/munge.key"
touch "$STATE/log/munged.log" && chown munge:munge "$STATE/log/munged.log"
runuser -u munge -- munged --force --socket="$MSOCK" --key-file="$STATE/munge/munge.key" \
    --pid-file="$STATE/munge/munged.pid" --log-file="$STATE/log/munged.log" \
    --seed-file="$STATE/munge/munged.seed" || fail "munged did not start"
wait_for "munged's pid file" test -s "$STATE/munge/munged.pid"
cp "$STATE/munge/munged.pid" "$STATE/pids/munged.pid"
wait_for "munge credential round trip" bash -c "munge -n -S '$MSOCK' | unmunge -S '$MSOCK'"

# ---------------------------------------------------------------- slurmdbd (optional)
if [ "$ACCOUNTING" = slurmdbd ]; then
    DB="$STATE/mysql"
    mkdir -p "$DB/data"
    mariadb-install-db --no-defaults --user=root --datadir="$DB/data" --skip-test-db \
        --auth-root-authentication-method=socket >"$STATE/log/mariadb-install.log" 2>&1 \
        || fail "mariadb-install-db failed"
    # A private server: unix socket only, no TCP, its own data dir; detached, no stdio.
    setsid mariadbd --no-defaults --user=root --datadir="$DB/data" --socket="$DB/mysql.sock" \
        --pid-file="$STATE/pids/mariadbd.pid" --skip-networking --log-error="$STATE/log/mariadbd.log" \
        --innodb-buffer-pool-size=64M --innodb-log-file-size=16M </dev/null >/dev/null 2>&1 &
    wait_for "MariaDB" mariadb --no-defaults -S "$DB/mysql.sock" -u root -e "select 1"
    wait_for "MariaDB's pid file" test -s "$STATE/pids/mariadbd.pid"
    export MYSQL_UNIX_PORT="$DB/mysql.sock"   # where slurmdbd's client library connects
    sed -e "s|@STATE@|$STATE|g" -e "s|@DBD_PORT@|$((PORT + 2))|g" -e "s|@DB_SOCKET@|$DB/mysql.sock|g" \
        "$here/slurm/slurmdbd.conf.in" >"$STATE/slurmdbd.conf"
    chmod 600 "$STATE/slurmdbd.conf"
    acct_lines="AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
AccountingStoragePort=$((PORT + 2))
AccountingStoragePass=$MSOCK
JobCompType=jobcomp/none"
else
    acct_lines="AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none"
fi

# ---------------------------------------------------------------- slurm.conf
# The node's layout as slurmd sees it (CPUs, sockets, cores, threads), memory a little
# under the machine's so that the node is never drained for "Low RealMemory".
hw="$(slurmd -C 2>/dev/null | head -n 1 | tr ' ' '\n' | grep -E '^(CPUs|Boards|SocketsPerBoard|CoresPerSocket|ThreadsPerCore)=' | tr '\n' ' ')"
[ -n "$hw" ] || hw="CPUs=$(nproc)"
cpus="$(nproc)"
mem_mb=$(( $(awk '/^MemTotal:/ {print $2}' /proc/meminfo) * 9 / 10 / 1024 ))
def_mem=$(( mem_mb / cpus / 2 ))
[ "$def_mem" -gt 0 ] || def_mem=256
[ "$def_mem" -le 2000 ] || def_mem=2000
python3 - "$here/slurm/slurm.conf.in" "$STATE/slurm.conf" <<PY
import sys
text = open(sys.argv[1]).read()
for key, value in {
    "STATE": "$STATE", "CTLD_PORT": "$PORT", "SLURMD_PORT": "$((PORT + 1))",
    "NODE": "$NODE", "NODE_HW": "$hw".strip(), "MEM_MB": "$mem_mb",
    "DEF_MEM_PER_CPU": "$def_mem", "ACCOUNTING": """$acct_lines""",
}.items():
    text = text.replace("@" + key + "@", value)
import re
assert not re.search(r"@[A-Z_]+@", text), "unfilled placeholder in slurm.conf"
open(sys.argv[2], "w").write(text)
PY
# The clients inside a job find the config only at the default path: the SLURM plugin's
# job step drops SLURM_CONF from the environment of its nested srun. So the config is
# installed as /etc/slurm/slurm.conf, unless a site config that is not ours is there.
mkdir -p /etc/slurm
{ echo "$MARK (state: $STATE)"; cat "$STATE/slurm.conf"; } >"$SITE_CONF.tmp" && mv "$SITE_CONF.tmp" "$SITE_CONF"
echo "$SITE_CONF" >"$STATE/installed-conf"
export SLURM_CONF="$SITE_CONF"
printf 'export SLURM_CONF=%q\n' "$SLURM_CONF" >"$STATE/env"

if [ "$ACCOUNTING" = slurmdbd ]; then
    # slurmdbd has no -f: it reads slurmdbd.conf beside the slurm.conf that SLURM_CONF names.
    SLURM_CONF="$STATE/slurm.conf" slurmdbd || fail "slurmdbd did not start"
    wait_for "slurmdbd's pid file" test -s "$STATE/pids/slurmdbd.pid"
    wait_for "slurmdbd" sacctmgr -i list cluster
    sacctmgr -i add cluster sphci >/dev/null 2>&1 || true
fi

# ---------------------------------------------------------------- slurmctld, slurmd
slurmctld -f "$SLURM_CONF" -c || fail "slurmctld did not start"
wait_for "slurmctld's pid file" pid_alive "$STATE/pids/slurmctld.pid"
wait_for "slurmctld answering" bash -c "scontrol ping | grep -q UP"
slurmd -f "$SLURM_CONF" -N "$NODE" || fail "slurmd did not start"
wait_for "slurmd's pid file" pid_alive "$STATE/pids/slurmd.pid"
node_idle() {
    local s
    s="$(sinfo -h -n "$NODE" -o %T 2>/dev/null)"
    case "$s" in idle) return 0;; *drain*|*down*|*fail*) fail "node $NODE is $s: $(scontrol show node "$NODE" | grep -i reason)";; esac
    return 1
}
end=$(( $(date +%s) + TIMEOUT ))
until node_idle; do
    [ "$(date +%s)" -lt "$end" ] || fail "node $NODE not idle within $TIMEOUT s (state: $(sinfo -h -n "$NODE" -o %T 2>&1))"
    sleep 0.2
done

ok=1
say "node $NODE idle after $(elapsed) s ($cpus CPUs, ${mem_mb} MB, accounting: $ACCOUNTING, state: $STATE)"
for d in munged mariadbd slurmdbd slurmctld slurmd; do
    [ -s "$STATE/pids/$d.pid" ] && say "  $d pid $(cat "$STATE/pids/$d.pid")"
done
cat "$STATE/env"
