#!/bin/bash
# Small-model start-up side by side (issue 17): the default run and a fresh process's start-up phases,
# for an older checkout of this repository against this one, alternating, one warm-up each (warm
# Taichi caches), in this venv. Usage:
#   git worktree add --detach /tmp/old <commit>
#   bash benchmarks/side_by_side.sh /tmp/old [runs]
# Prints the wall time of each `ancf-blade run` and benchmarks/startup_phases.py's phases of each tree.
set -u
OLD=$(cd "$1" && pwd); NEW=$(cd "$(dirname "$0")/.." && pwd); RUNS=${2:-3}
PY=${PYTHON:-$NEW/.venv/bin/python}
echo "load before: $(cat /proc/loadavg)"
run() { # $1: tree
  local d s e rc; d=$(mktemp -d); cd "$d" || exit 1
  s=$(date +%s.%N); PYTHONPATH=$1 "$PY" -m ancf_taichi.cli run > "$d/log" 2>&1; rc=$?; e=$(date +%s.%N)
  echo "$(echo "$e - $s" | bc) s (rc $rc)"; cd / && rm -rf "$d"
}
for t in "$OLD" "$NEW"; do echo "warm-up $t: $(run "$t")"; done
for i in $(seq "$RUNS"); do
  for t in "$OLD" "$NEW"; do echo "default run $t: $(run "$t")"; done
done
for i in $(seq "$RUNS"); do
  for t in "$OLD" "$NEW"; do
    echo "--- startup phases $t"; PYTHONPATH=$t "$PY" "$t/benchmarks/startup_phases.py" 2>/dev/null | grep -v Taichi
  done
done
echo "load after: $(cat /proc/loadavg)"
