#!/usr/bin/env bash
# Stop the single-node SLURM cluster that cluster/slurm-up.sh started, by the pids it recorded
# (slurmd, slurmctld, slurmdbd, MariaDB, munged), in reverse order. Keeps the state folder
# (configs, logs, database); `--purge` removes it too.
source "$(dirname "$0")/common.sh"
for name in slurmd slurmctld slurmdbd mariadb munged; do stop "$name"; done
[ "$(readlink /etc/slurm/slurm.conf 2>/dev/null)" = "$STATE/etc/slurm.conf" ] && rm -f /etc/slurm/slurm.conf
if [ "${1:-}" = "--purge" ]; then rm -rf "$STATE/etc" "$STATE/spool" "$STATE/mariadb" "$STATE/log" "$STATE"/*.own.pid "$STATE/db.pass"; say "purged $STATE"; fi
