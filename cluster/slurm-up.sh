#!/usr/bin/env bash
# Start a single-node SLURM cluster on this machine: munge, a throwaway MariaDB, slurmdbd
# (accounting, so that sacct answers), slurmctld and slurmd on this host, one partition `cpu`
# with this machine's cores, and an account `hab` for the submitting user. Installs the Debian
# packages it needs (apt-get) when they are missing. Idempotent: a running cluster is left alone.
#
#   cluster/slurm-up.sh            # then sbatch, sacct, snakemake --profile cluster/profile ...
#   cluster/slurm-down.sh          # stops exactly what this started (by pid)
#
# Everything lives under cluster/state/ (gitignored): configs, pid files, logs, spool, database;
# /etc/slurm/slurm.conf is a link to the config there (slurm-down.sh removes it).
# Run as root (the daemons run as root, munged as the munge user). No systemd or cgroups needed.
source "$(dirname "$0")/common.sh"

HOST="$(hostname -s)"
CPUS="${HAB_SLURM_CPUS:-$(nproc)}"
MEM_MB="${HAB_SLURM_MEM_MB:-16000}"
CTLD_PORT="${HAB_SLURM_PORT:-6817}"
SLURMD_PORT=$((CTLD_PORT + 1))
DBD_PORT=$((CTLD_PORT + 2))
DB_PORT="${HAB_SLURM_DB_PORT:-3307}"
ETC="$STATE/etc"
export SLURM_CONF="$ETC/slurm.conf"

[ "$(id -u)" -eq 0 ] || die "run as root (slurmd and munged need it); there is no sudo here"
if alive slurmctld && alive slurmd && [ -z "${HAB_SLURM_REFRESH:-}" ]; then say "already up"; exit 0; fi

apt_install munge slurm-wlm slurmdbd mariadb-server mariadb-client
mkdir -p "$ETC" "$STATE/log" "$STATE/spool/slurmd" "$STATE/spool/slurmctld"

render() {  # render TEMPLATE OUT: substitute the @NAME@ placeholders
    sed -e "s|@HOST@|$HOST|g" -e "s|@STATE@|$STATE|g" -e "s|@CPUS@|$CPUS|g" -e "s|@MEM_MB@|$MEM_MB|g" \
        -e "s|@CTLD_PORT@|$CTLD_PORT|g" -e "s|@SLURMD_PORT@|$SLURMD_PORT|g" -e "s|@DBD_PORT@|$DBD_PORT|g" \
        -e "s|@DB_PORT@|$DB_PORT|g" -e "s|@DB_PASS@|$DB_PASS|g" "$1" >"$2.tmp" && mv "$2.tmp" "$2"
}

# munge: the Debian package made /etc/munge/munge.key; its socket lives in /run/munge.
if ! alive munged; then
    [ -f /etc/munge/munge.key ] || { mungekey --create --keyfile=/etc/munge/munge.key; chown munge:munge /etc/munge/munge.key; chmod 400 /etc/munge/munge.key; }
    install -d -o munge -g munge -m 755 /run/munge /var/log/munge /var/lib/munge
    setsid setpriv --reuid munge --regid munge --init-groups /usr/sbin/munged --foreground --pid-file=/run/munge/munged.pid \
        </dev/null >"$STATE/log/munged.log" 2>&1 &
    echo $! >"$STATE/munged.pid"
    wait_for 20 munged munge -n
    say "munged up (pid $(cat "$STATE/munged.pid"))"
fi

# MariaDB for slurmdbd: a private data folder, on 127.0.0.1:$DB_PORT and a socket in the state folder.
DB_DIR="$STATE/mariadb"
DB_SOCK="$STATE/mariadb.sock"
[ -f "$STATE/db.pass" ] || { head -c 18 /dev/urandom | base64 | tr -d '/+=' >"$STATE/db.pass"; chmod 600 "$STATE/db.pass"; }
DB_PASS="$(cat "$STATE/db.pass")"
if ! alive mariadb; then
    if [ ! -d "$DB_DIR/mysql" ]; then
        mariadb-install-db --datadir="$DB_DIR" --user=root --auth-root-authentication-method=socket \
            >"$STATE/log/mariadb-install.log" 2>&1 || die "mariadb-install-db failed; see $STATE/log/mariadb-install.log"
    fi
    setsid /usr/sbin/mariadbd --no-defaults --datadir="$DB_DIR" --socket="$DB_SOCK" --port="$DB_PORT" \
        --bind-address=127.0.0.1 --user=root --pid-file="$STATE/mariadb.own.pid" --innodb-buffer-pool-size=64M \
        </dev/null >"$STATE/log/mariadb.log" 2>&1 &
    echo $! >"$STATE/mariadb.pid"
    wait_for 60 mariadb mariadb --no-defaults --socket="$DB_SOCK" -u root -e "select 1"
    mariadb --no-defaults --socket="$DB_SOCK" -u root -e "
        CREATE USER IF NOT EXISTS 'slurm'@'127.0.0.1' IDENTIFIED BY '$DB_PASS';
        CREATE USER IF NOT EXISTS 'slurm'@'localhost' IDENTIFIED BY '$DB_PASS';
        GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1';
        GRANT ALL ON slurm_acct_db.* TO 'slurm'@'localhost';"
    say "mariadb up on 127.0.0.1:$DB_PORT (pid $(cat "$STATE/mariadb.pid"))"
fi

render "$CLUSTER_DIR/slurm.conf.in" "$ETC/slurm.conf"
render "$CLUSTER_DIR/slurmdbd.conf.in" "$ETC/slurmdbd.conf"
chmod 600 "$ETC/slurmdbd.conf"
# The commands find the config at SLURM's default place, as on a real cluster: jobs do not keep
# SLURM_CONF (Snakemake's executor clears the SLURM_* variables inside a job before it calls srun).
mkdir -p /etc/slurm
if [ -e /etc/slurm/slurm.conf ] && [ "$(readlink /etc/slurm/slurm.conf)" != "$ETC/slurm.conf" ]; then
    die "/etc/slurm/slurm.conf exists and is not this cluster's; move it away first"
fi
ln -sfn "$ETC/slurm.conf" /etc/slurm/slurm.conf

if ! alive slurmdbd; then
    setsid /usr/sbin/slurmdbd -D </dev/null >"$STATE/log/slurmdbd.out" 2>&1 &
    echo $! >"$STATE/slurmdbd.pid"
    wait_for 60 slurmdbd sacctmgr -n list cluster
    say "slurmdbd up (pid $(cat "$STATE/slurmdbd.pid"))"
fi
# The cluster, its account and the submitting user's association (what AccountingStorageEnforce checks).
sacctmgr -n list cluster format=cluster | grep -qw hab || sacctmgr -i add cluster hab >/dev/null
sacctmgr -n list account format=account | grep -qw hab || sacctmgr -i add account hab Description=hab Organization=hab >/dev/null
sacctmgr -n show assoc where user="$(id -un)" account=hab format=user | grep -q . \
    || sacctmgr -i add user "$(id -un)" Account=hab DefaultAccount=hab >/dev/null

if ! alive slurmctld; then
    setsid /usr/sbin/slurmctld -D -i </dev/null >"$STATE/log/slurmctld.out" 2>&1 &
    echo $! >"$STATE/slurmctld.pid"
    wait_for 60 slurmctld scontrol ping
    say "slurmctld up (pid $(cat "$STATE/slurmctld.pid"))"
fi
if ! alive slurmd; then
    setsid /usr/sbin/slurmd -D </dev/null >"$STATE/log/slurmd.out" 2>&1 &
    echo $! >"$STATE/slurmd.pid"
    node_idle() { sinfo -h -N -o %t | grep -qE '^(idle|mix|alloc)'; }
    wait_for 60 "slurmd (node $HOST idle in sinfo)" node_idle
    say "slurmd up (pid $(cat "$STATE/slurmd.pid"))"
fi
sinfo -N -o "%N %P %t %c %m" >&2
say "ready (config: /etc/slurm/slurm.conf -> $SLURM_CONF)"
