#!/usr/bin/env bash
# Bring up a one-node Slurm cluster on 127.0.0.1, by hand (no systemd), for CI.
#
#   bash .ci/slurm/up.sh            # install if needed, start munged/slurmctld/slurmd
#   source "${SLURM_STATE:-/tmp/gearsweep-slurm}/env.sh"   # exports SLURM_CONF etc.
#   bash .ci/slurm/down.sh          # stops exactly what this started, by pid
#
# Idempotent: packages are installed only if missing, the munge key is created only if
# missing, a munged that already answers is reused (and then never stopped by down.sh),
# and daemons still running from an earlier up.sh (same state dir) are kept.
# See .ci/slurm/README.md for why each setting is there.
set -euo pipefail

STATE=${SLURM_STATE:-/tmp/gearsweep-slurm}
CTLD_PORT=${SLURM_CTLD_PORT:-6817}
SLURMD_PORT=${SLURMD_PORT:-6818}
UP_TIMEOUT=${SLURM_UP_TIMEOUT:-60}
PKGS=(slurmctld slurmd slurm-client munge)

log() { echo "[slurm-up] $*"; }
die() { echo "[slurm-up] ERROR: $*" >&2; exit 1; }

[ "$(id -u)" = 0 ] || die "must run as root (installs packages, starts munged as munge)"
T0=$(date +%s.%N)
elapsed() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}'; }

# --- 1. packages ------------------------------------------------------------------------
missing=()
for p in "${PKGS[@]}"; do
    if [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" != "install ok installed" ]; then
        missing+=("$p")
    fi
done
if [ ${#missing[@]} -gt 0 ]; then
    log "installing: ${missing[*]}"
    # The packages' postinst would start the daemons through invoke-rc.d where no
    # policy-rc.d forbids it (this machine kind has one that does). We start them by hand,
    # so forbid it for the install if nothing does already.
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d
        chmod 0755 /usr/sbin/policy-rc.d
        trap 'rm -f /usr/sbin/policy-rc.d' EXIT
    fi
    apt_install() {
        DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
            -o Dpkg::Use-Pty=0 "${PKGS[@]}" </dev/null
    }
    if ! apt_install; then
        log "install failed; running apt-get update and retrying"
        apt-get update -o Dpkg::Use-Pty=0 </dev/null
        apt_install
    fi
    log "packages installed in $(elapsed "$T0") s"
    if [ "$(trap -p EXIT)" ]; then rm -f /usr/sbin/policy-rc.d; trap - EXIT; fi
else
    log "packages already installed"
fi
command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v sbatch >/dev/null \
    && command -v munged >/dev/null || die "Slurm/munge binaries not found after install"

mkdir -p "$STATE/log" "$STATE/ctld" "$STATE/spool"
chmod 0755 "$STATE"

# pid helpers: a pid file counts only if the process is alive AND is the expected program
# (protects against pid reuse after a crash or a reboot of a kept machine).
alive() { # alive PIDFILE COMM
    local pid
    [ -s "$1" ] || return 1
    pid=$(cat "$1")
    [ -d "/proc/$pid" ] || return 1
    [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$2" ] || return 1
    # a zombie (dead, not yet reaped by its parent) is not running
    [ "$(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null)" != Z ]
}

# --- 2. munge ----------------------------------------------------------------------------
munge_ok() { munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; }

if munge_ok; then
    if alive "$STATE/munged.pid" munged; then
        log "munged already running (started by us, pid $(cat "$STATE/munged.pid"))"
    else
        rm -f "$STATE/munged.pid"
        log "a munged is already answering; reusing it (down.sh will not stop it)"
    fi
else
    rm -f "$STATE/munged.pid"
    if [ ! -s /etc/munge/munge.key ]; then
        log "creating /etc/munge/munge.key"
        install -d -o munge -g munge -m 0700 /etc/munge
        if command -v mungekey >/dev/null; then
            mungekey --create --keyfile=/etc/munge/munge.key --force
        else
            dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
        fi
    fi
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
    # munged refuses to run as root against a munge-owned key; it wants its runtime dir
    # (systemd's RuntimeDirectory=munge) owned by munge.
    install -d -o munge -g munge -m 0755 /run/munge
    install -d -o munge -g munge -m 0700 /var/log/munge /var/lib/munge
    # Foreground (-F) under setpriv (which execs, no extra fork), so $! is munged's pid.
    setpriv --reuid=munge --regid=munge --init-groups -- \
        munged --foreground --force \
        </dev/null >>"$STATE/log/munged.out" 2>&1 &
    echo $! >"$STATE/munged.pid"
    for _ in $(seq 1 50); do munge_ok && break; sleep 0.1; done
    munge_ok || { cat "$STATE/log/munged.out" /var/log/munge/munged.log 2>/dev/null | tail -20 >&2;
                  die "munged did not come up (munge -n | unmunge fails)"; }
    log "munged started (pid $(cat "$STATE/munged.pid"))"
fi

# --- 3. slurm.conf -------------------------------------------------------------------------
NODE=$(hostname -s)
# Hardware as slurmd itself sees it (needs no config); configuring more than slurmd finds
# would drain the node ("Low RealMemory", "Low CPUs").
HW=$(slurmd -C 2>/dev/null | head -1)
hw() { sed -n "s/.*\b$1=\([0-9]*\).*/\1/p" <<<"$HW"; }
CPUS=$(hw CPUs); SOCKETS=$(hw SocketsPerBoard); CORES=$(hw CoresPerSocket); THREADS=$(hw ThreadsPerCore)
HWMEM=$(hw RealMemory)
[ -n "$CPUS" ] || { CPUS=$(nproc); SOCKETS=1; CORES=$CPUS; THREADS=1; }
[ -n "$HWMEM" ] || HWMEM=$(free -m | awk '/^Mem:/{print $2}')
# Leave a margin (10 %, at least 256 MB) so a slightly different reading never drains it.
MEM=$(awk -v m="$HWMEM" 'BEGIN{d=int(m/10); if (d<256) d=256; r=m-d; if (r<100) r=100; print r}')
# CR_Core gives one task per core. With hyperthreads a single-core task still gets a whole
# core, so on a 1-core/2-thread box only one task would run; fall back to CR_CPU there.
SELECT_PARAMS=CR_Core
[ "${THREADS:-1}" -gt 1 ] && SELECT_PARAMS=CR_CPU

CONF="$STATE/slurm.conf"
NEWCONF=$(mktemp)
cat >"$NEWCONF" <<EOF
# Written by .ci/slurm/up.sh -- one-node CI cluster, everything on 127.0.0.1.
ClusterName=gearsweep-ci
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
# A requeued job waits cred_expire seconds before it may start again (default 120): short, so
# the time-limit test's self-requeued task restarts within seconds.
AuthInfo=cred_expire=10
CredType=cred/munge
MpiDefault=none
# Bind the daemons to the address their name resolves to (127.0.0.1), not to 0.0.0.0.
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
# Debian's default MailProg (/usr/bin/mail) is not installed: silence the startup error.
MailProg=/bin/true
# No cgroups, no systemd: plain /proc process tracking and no task binding.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=$SELECT_PARAMS
ReturnToService=2
# Paths all inside the state dir.
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/spool
SlurmctldPidFile=$STATE/slurmctld.daemon.pid
SlurmdPidFile=$STATE/slurmd.daemon.pid
SlurmctldLogFile=$STATE/log/slurmctld.log
SlurmdLogFile=$STATE/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# Short timeouts: a CI cluster that is not up in seconds is broken.
SlurmctldTimeout=30
SlurmdTimeout=30
MessageTimeout=10
InactiveLimit=0
KillWait=5
Waittime=0
MinJobAge=300
NodeName=$NODE NodeAddr=127.0.0.1 NodeHostname=$NODE CPUs=$CPUS Sockets=$SOCKETS CoresPerSocket=$CORES ThreadsPerCore=$THREADS RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
# No cgroup.conf: with proctrack/linuxproc, task/none and jobacct_gather/none no cgroup
# plugin is loaded, so slurmd 22.05 never reads one (checked: nothing about cgroups in
# the logs). A stale one from an older up.sh is removed.
rm -f "$STATE/cgroup.conf"
conf_changed=1
if [ -f "$CONF" ] && cmp -s "$NEWCONF" "$CONF"; then conf_changed=0; fi
mv "$NEWCONF" "$CONF"; chmod 0644 "$CONF"

cat >"$STATE/env.sh" <<EOF
# Written by .ci/slurm/up.sh: source this to talk to the CI cluster.
export SLURM_CONF=$CONF
export SLURM_STATE=$STATE
export GEARSWEEP_SLURM_NODE=$NODE
export GEARSWEEP_SLURM_PARTITION=debug
EOF
export SLURM_CONF="$CONF"

# The Debian tools default to /etc/slurm/slurm.conf. Point it at ours only if nothing is
# there (or it is already our link); a real config is never replaced.
# (-e is false for a dangling link, e.g. one left by an earlier run whose state dir is gone.)
if [ ! -e /etc/slurm/slurm.conf ] || [ "$(readlink /etc/slurm/slurm.conf 2>/dev/null)" = "$CONF" ]; then
    mkdir -p /etc/slurm
    ln -sfn "$CONF" /etc/slurm/slurm.conf
    echo "$CONF" >"$STATE/etc-link"
fi

# --- 4. daemons ----------------------------------------------------------------------------
if alive "$STATE/slurmctld.pid" slurmctld && alive "$STATE/slurmd.pid" slurmd && [ $conf_changed = 0 ]; then
    log "slurmctld (pid $(cat "$STATE/slurmctld.pid")) and slurmd (pid $(cat "$STATE/slurmd.pid")) already running"
else
    # A half-up or reconfigured cluster is restarted from scratch (only our own pids).
    if alive "$STATE/slurmctld.pid" slurmctld || alive "$STATE/slurmd.pid" slurmd; then
        log "restarting our daemons (config changed or one of them died)"
        SLURM_STATE="$STATE" KEEP_MUNGE=1 bash "$(dirname "$0")/down.sh"
    fi
    for port in "$CTLD_PORT" "$SLURMD_PORT"; do
        if command -v ss >/dev/null && ss -Hltn "sport = :$port" 2>/dev/null | grep -q .; then
            die "port $port is already in use (another Slurm?); set SLURM_CTLD_PORT/SLURMD_PORT"
        fi
    done
    T1=$(date +%s.%N)
    # -D: stay in the foreground so $! is the daemon; -c: start with a clean job/node state;
    # stdin/stdout/stderr detached so the caller's pipes are not held open.
    slurmctld -D -c -f "$CONF" </dev/null >>"$STATE/log/slurmctld.out" 2>&1 &
    echo $! >"$STATE/slurmctld.pid"
    slurmd -D -N "$NODE" -f "$CONF" </dev/null >>"$STATE/log/slurmd.out" 2>&1 &
    echo $! >"$STATE/slurmd.pid"
    log "started slurmctld (pid $(cat "$STATE/slurmctld.pid")) and slurmd (pid $(cat "$STATE/slurmd.pid"))"

    dump_logs() {
        for f in slurmctld.out slurmctld.log slurmd.out slurmd.log; do
            [ -f "$STATE/log/$f" ] && { echo "----- $STATE/log/$f (tail)"; tail -30 "$STATE/log/$f"; }
        done >&2
        sinfo -R 2>&1 >&2 || true
    }
    deadline=$(( $(date +%s) + UP_TIMEOUT ))
    st=""
    while :; do
        alive "$STATE/slurmctld.pid" slurmctld || { dump_logs; die "slurmctld exited during startup"; }
        alive "$STATE/slurmd.pid" slurmd || { dump_logs; die "slurmd exited during startup"; }
        st=$(sinfo -h -N -n "$NODE" -o %T 2>/dev/null | head -1 || true)
        [ "$st" = idle ] && break
        if [ "$(date +%s)" -ge "$deadline" ]; then
            dump_logs
            die "node $NODE not idle after ${UP_TIMEOUT}s (state: '${st:-no answer}')"
        fi
        sleep 0.5
    done
    log "node $NODE idle after $(elapsed "$T1") s"
fi
sinfo
log "up in $(elapsed "$T0") s total; now: source $STATE/env.sh"
