#!/usr/bin/env bash
# Wall time of the README's first command on a fresh machine, as a new user meets it:
# a fresh clone of REV into a temporary folder, a new virtual environment, then
# `pip install . && dubtour demo` (the install, the build of the core, the first run).
#
#   benchmarks/bench_install.sh [REV ...]     # default: HEAD; e.g. HEAD 0e46932 (the Numba tree)
#
# Each revision is timed in turn in one run, so both see the same machine; the load is printed.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
revs=("$@")
[ ${#revs[@]} -eq 0 ] && revs=(HEAD)
for rev in "${revs[@]}"; do
  work="$(mktemp -d)"
  git clone -q "$repo" "$work/repo"
  git -C "$work/repo" checkout -q "$rev"
  python3 -m venv "$work/venv"
  "$work/venv/bin/python" -m pip install -q --upgrade pip 2>/dev/null
  load="$(cut -d' ' -f1 /proc/loadavg)"
  start=$(date +%s.%N)
  (cd "$work/repo" && "$work/venv/bin/pip" install -q . >/dev/null 2>&1)
  mid=$(date +%s.%N)
  (cd "$work" && "$work/venv/bin/dubtour" demo >/dev/null)
  end=$(date +%s.%N)
  size=$(du -sm "$work/venv" | cut -f1)
  printf '%s (%s): install %.1f s, demo %.1f s, total %.1f s; venv %s MB; load before %s\n' \
    "$rev" "$(git -C "$work/repo" rev-parse --short HEAD)" "$(echo "$mid - $start" | bc)" \
    "$(echo "$end - $mid" | bc)" "$(echo "$end - $start" | bc)" "$size" "$load"
  rm -rf "$work"
done
