# Shared helpers of the cluster scripts (sourced, not run). Everything a script starts runs from
# here with a pid file under cluster/state/ (gitignored); the down scripts stop exactly those pids.
set -euo pipefail
CLUSTER_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
STATE="${HAB_CLUSTER_STATE:-$CLUSTER_DIR/state}"
mkdir -p "$STATE"

say() { echo "[$(basename "$0")] $*" >&2; }
die() { say "error: $*"; exit 1; }

# apt_install PKG...: install the Debian packages that are missing (apt-get update once per state dir).
apt_install() {
    local missing=()
    for p in "$@"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
    [ ${#missing[@]} -eq 0 ] && return 0
    command -v apt-get >/dev/null || die "apt-get not found: install ${missing[*]} with this system's package manager"
    if [ ! -f "$STATE/apt-updated" ]; then apt-get update -qq && touch "$STATE/apt-updated"; fi
    say "installing ${missing[*]} (apt-get)"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >"$STATE/apt.log" 2>&1 \
        || die "apt-get install ${missing[*]} failed; see $STATE/apt.log"
}

# alive NAME: true when NAME's pid file names a running process.
alive() { local f="$STATE/$1.pid"; [ -f "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null; }

# wait_for SECONDS WHAT CMD...: retry CMD once a second until it succeeds, else fail naming WHAT.
wait_for() {
    local n="$1" what="$2"; shift 2
    for _ in $(seq "$n"); do "$@" >/dev/null 2>&1 && return 0; sleep 1; done
    die "$what did not come up within ${n} s (logs in $STATE)"
}

# stop NAME: TERM the pid in NAME's pid file, wait up to 20 s, then KILL; remove the pid file.
stop() {
    local f="$STATE/$1.pid" pid
    [ -f "$f" ] || return 0
    pid="$(cat "$f")"
    if kill -0 "$pid" 2>/dev/null; then
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 20); do kill -0 "$pid" 2>/dev/null || break; sleep 1; done
        kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null || true
        say "stopped $1 (pid $pid)"
    fi
    rm -f "$f"
}
