#!/usr/bin/env bash
# `make cluster-check`: start the single-node SLURM cluster and the PostgreSQL server (each only if
# it is not up), run tests/test_cluster.py in full, print what it measured (sacct listing, the
# study's trial table, timings; also in cluster/state/check/), then stop what this started.
source "$(dirname "$0")/common.sh"
REPO="$(cd "$CLUSTER_DIR/.." && pwd)"
PY="${PY:-$REPO/.venv/bin/python}"
started=()
alive slurmctld || started+=(slurm)
alive postgres || started+=(postgres)
cleanup() { for s in "${started[@]}"; do "$CLUSTER_DIR/$s-down.sh" || true; done; }
trap cleanup EXIT
"$CLUSTER_DIR/slurm-up.sh"
"$CLUSTER_DIR/postgres-up.sh" >/dev/null
rm -rf "$STATE/check"
rc=0
(cd "$REPO" && HAB_CLUSTER_CHECK=1 HAB_CLUSTER_REPORT="$STATE/check" "$PY" -m pytest tests/test_cluster.py -v -rs -p no:cacheprovider "$@") || rc=$?
for f in "$STATE"/check/*.txt; do [ -f "$f" ] && { echo; echo "== $(basename "$f")"; cat "$f"; }; done
exit $rc
