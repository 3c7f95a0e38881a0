#!/usr/bin/env bash
# The peer benchmark in one command (see benches/peer/README.md):
#
#   bash benches/peer/run.sh [CASE ...]
#
# CASE is a name under benches/peer/cases (default: all of them). For each case it runs the
# project three times (the start state with solver.max_iterations = 0, the minimisation on two
# threads and on one), then benches/peer/peer.py, which rebuilds the same energy in DOLFINx and
# minimises it from the same start with SciPy and PETSc TAO. Tables go to stdout and to
# $OUT/<case>/table.md, rows to $OUT/<case>/peer.json (OUT defaults to out/peer).
#
# Environment: OUT, METHODS (a comma list for peer.py --methods), MAX_SECONDS (per method,
# default 600), PRECONDITIONER (the project's solver.preconditioner for every case, results
# under $OUT/<case>-<preconditioner>; default: each case's own). Installs Debian's python3-dolfinx, python3-dolfin, python3-scipy, python3-h5py
# when missing;
# not part of CI.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-out/peer}
MAX_SECONDS=${MAX_SECONDS:-600}

need=()
/usr/bin/python3 -c "import dolfinx" 2>/dev/null || need+=(python3-dolfinx)
/usr/bin/python3 -c "import dolfin" 2>/dev/null || need+=(python3-dolfin)
/usr/bin/python3 -c "import scipy" 2>/dev/null || need+=(python3-scipy)
/usr/bin/python3 -c "import h5py" 2>/dev/null || need+=(python3-h5py)
if [ ${#need[@]} -gt 0 ]; then
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then
        command -v sudo >/dev/null 2>&1 || { echo "run.sh: ${need[*]} missing, and neither root nor sudo to install them" >&2; exit 1; }
        sudo="sudo"
    fi
    echo "installing ${need[*]} (Debian packages)" >&2
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q "${need[@]}"
fi
bash scripts/install-deps.sh
echo "building the project (release, a few minutes the first time)" >&2
cargo build --release -q -p cli
cli=target/release/ecm-remodel

cases=("$@")
if [ ${#cases[@]} -eq 0 ]; then
    for f in benches/peer/cases/*.toml; do cases+=("$(basename "$f" .toml)"); done
fi
for c in "${cases[@]}"; do
    toml=benches/peer/cases/$c.toml
    [ -f "$toml" ] || { echo "run.sh: no case $toml" >&2; exit 2; }
    dir=$OUT/$c${PRECONDITIONER:+-$PRECONDITIONER}
    rm -rf "$dir"
    mkdir -p "$dir"
    if [ -n "${PRECONDITIONER:-}" ]; then
        grep -q '^preconditioner = ' "$toml" || { echo "run.sh: $toml has no preconditioner line" >&2; exit 2; }
        sed "s/^preconditioner = .*/preconditioner = \"$PRECONDITIONER\"/" "$toml" > "$dir/case.toml"
        toml=$dir/case.toml
    fi
    sed 's/^max_iterations = .*/max_iterations = 0/' "$toml" > "$dir/start.toml"
    echo "== $c: the project's start state and runs" >&2
    # The start state: 0 iterations, so not converged by design (its warning is expected).
    $cli run "$dir/start.toml" --out "$dir/start" --quiet > "$dir/start.log" 2>&1 ||
        { cat "$dir/start.log" >&2; exit 1; }
    $cli run "$toml" --out "$dir/ours" --threads 2 --quiet > /dev/null
    $cli run "$toml" --out "$dir/ours-1-thread" --threads 1 --quiet > /dev/null
    args=("$dir/start" "$dir/ours" "$dir/ours-1-thread" --json "$dir/peer.json" --max-seconds "$MAX_SECONDS")
    [ -z "${METHODS:-}" ] || args+=(--methods "$METHODS")
    /usr/bin/python3 benches/peer/peer.py "${args[@]}" | tee "$dir/table.md"
done
