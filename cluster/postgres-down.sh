#!/usr/bin/env bash
# Stop the PostgreSQL server that cluster/postgres-up.sh started, by its pid (SIGINT: PostgreSQL's
# fast shutdown, which ends open sessions). Keeps the data folder; `--purge` removes it too.
source "$(dirname "$0")/common.sh"
f="$STATE/postgres.pid"
if [ -f "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null; then
    kill -INT "$(cat "$f")"
    for _ in $(seq 30); do kill -0 "$(cat "$f")" 2>/dev/null || break; sleep 1; done
    kill -0 "$(cat "$f")" 2>/dev/null || say "stopped postgres (pid $(cat "$f"))"
fi
stop postgres
if [ "${1:-}" = "--purge" ]; then
    data="$(cat "$STATE/postgres.datadir" 2>/dev/null || echo "$STATE/postgres")"
    rm -rf "$data" "$data.sock" "$STATE/pgsock" "$STATE/postgres.url" "$STATE/pg.pass" "$STATE/postgres.datadir"
    say "purged the PostgreSQL data ($data)"
fi
