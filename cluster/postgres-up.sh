#!/usr/bin/env bash
# Start a throwaway PostgreSQL cluster for Optuna studies on 127.0.0.1:$HAB_PG_PORT (default 55432),
# with a database `optuna` and a user `hab` whose password is generated here. Prints the storage URL
# (also in cluster/state/postgres.url, mode 600):
#
#   export HAB_TUNE_STORAGE="$(cluster/postgres-up.sh)"   # postgresql+psycopg2://hab:...@127.0.0.1:55432/optuna
#   hab tune 2023-07 --storage "$HAB_TUNE_STORAGE" &  hab tune 2023-07 --storage "$HAB_TUNE_STORAGE"
#   cluster/postgres-down.sh                            # stops it by its pid
#
# Uses Debian's PostgreSQL server binaries (installs `postgresql` with apt-get when missing). The
# data folder is cluster/state/postgres/ (owned by the postgres user); idempotent. Another port:
# HAB_PG_PORT=55433 cluster/postgres-up.sh.
source "$(dirname "$0")/common.sh"

PORT="${HAB_PG_PORT:-55432}"
PGDATA="$STATE/postgres"
URL_FILE="$STATE/postgres.url"

[ "$(id -u)" -eq 0 ] || die "run as root (the server runs as the postgres user)"
if alive postgres && [ -f "$URL_FILE" ]; then say "already up on 127.0.0.1:$PORT"; cat "$URL_FILE"; exit 0; fi

BIN="$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1)"
if [ -z "$BIN" ]; then apt_install postgresql; BIN="$(ls -d /usr/lib/postgresql/*/bin | sort -V | tail -1)"; fi
as_pg() { setpriv --reuid postgres --regid postgres --init-groups "$@"; }
# The server runs as `postgres`, which must reach its folders: in a checkout it cannot enter (a
# clone under /root), they go to /var/tmp instead (the path is kept in the state folder).
SOCK="$STATE/pgsock"
if ! as_pg test -x "$STATE"; then
    PGDATA="/var/tmp/hab-postgres-$(echo "$STATE" | md5sum | cut -c1-12)"
    SOCK="$PGDATA.sock"
fi
echo "$PGDATA" >"$STATE/postgres.datadir"

[ -f "$STATE/pg.pass" ] || { head -c 18 /dev/urandom | base64 | tr -d '/+=' >"$STATE/pg.pass"; chmod 600 "$STATE/pg.pass"; }
PASS="$(cat "$STATE/pg.pass")"
mkdir -p "$STATE/log"
if [ ! -f "$PGDATA/PG_VERSION" ]; then
    rm -rf "$PGDATA"; install -d -o postgres -g postgres -m 700 "$PGDATA"
    # initdb reads the superuser's password from a file of the postgres user's, removed at once
    pw="$(mktemp /tmp/hab-pgpw.XXXXXX)"
    install -o postgres -m 600 "$STATE/pg.pass" "$pw"
    as_pg "$BIN/initdb" -D "$PGDATA" -U postgres --pwfile="$pw" -A scram-sha-256 -E UTF8 \
        >"$STATE/log/postgres-initdb.log" 2>&1 || { rm -f "$pw"; die "initdb failed; see $STATE/log/postgres-initdb.log"; }
    rm -f "$pw"
fi
install -d -o postgres -g postgres -m 755 "$SOCK"
touch "$STATE/log/postgres.log"; chown postgres "$STATE/log/postgres.log"
# -c max_connections: every Optuna worker holds a few connections (heartbeat thread included).
setsid setpriv --reuid postgres --regid postgres --init-groups "$BIN/postgres" -D "$PGDATA" -p "$PORT" \
    -c listen_addresses=127.0.0.1 -c unix_socket_directories="$SOCK" -c max_connections=100 \
    -c fsync=off -c shared_buffers=32MB </dev/null >>"$STATE/log/postgres.log" 2>&1 &
echo $! >"$STATE/postgres.pid"
export PGPASSWORD="$PASS"
wait_for 60 postgres "$BIN/pg_isready" -h 127.0.0.1 -p "$PORT" -U postgres
psql_pg() { "$BIN/psql" -h 127.0.0.1 -p "$PORT" -U postgres -v ON_ERROR_STOP=1 -qtAc "$1"; }
[ "$(psql_pg "select 1 from pg_roles where rolname='hab'")" = 1 ] || psql_pg "create role hab login password '$PASS'"
[ "$(psql_pg "select 1 from pg_database where datname='optuna'")" = 1 ] || psql_pg "create database optuna owner hab"
echo "postgresql+psycopg2://hab:$PASS@127.0.0.1:$PORT/optuna" >"$URL_FILE.tmp" && chmod 600 "$URL_FILE.tmp" && mv "$URL_FILE.tmp" "$URL_FILE"
say "postgres up on 127.0.0.1:$PORT (pid $(cat "$STATE/postgres.pid")); storage URL in $URL_FILE"
cat "$URL_FILE"
