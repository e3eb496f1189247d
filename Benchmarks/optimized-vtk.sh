#!/usr/bin/env bash
# Prints the path of a Python with the optimized PyPI VTK wheel (the fair speed
# anchor: Debian's VTK is built -O0), creating the venv on first use.
#   PY=$(Benchmarks/optimized-vtk.sh) && "$PY" my_bench.py
# SORTLAST_VTK_WHEEL_VERSION (default 9.2.6, the generation ParaView 5.11 ships).
set -euo pipefail
ver="${SORTLAST_VTK_WHEEL_VERSION:-9.2.6}"
venv="${SORTLAST_BENCH_VENV:-$HOME/.cache/sortlast/venv-vtk-$ver}"
mkdir -p "$(dirname "$venv")"
exec 9>"$venv.lock"
flock 9
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import vtk" >/dev/null 2>&1; then
  # Debian's python3 lacks ensurepip without python3-venv; any CPython 3.11 with venv works.
  py=""
  for c in python3.11 python3; do
    if command -v "$c" >/dev/null && "$c" -c "import ensurepip, venv" >/dev/null 2>&1; then py="$c"; break; fi
  done
  [ -n "$py" ] || { echo "optimized-vtk.sh: no python with venv/ensurepip (apt install python3-venv)" >&2; exit 1; }
  "$py" -m venv "$venv" >&2
  "$venv/bin/pip" install -q "vtk==$ver" numpy >&2
fi
echo "$venv/bin/python"
