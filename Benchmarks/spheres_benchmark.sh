#!/usr/bin/env bash
# Molecular spheres benchmark, one command:
#   Benchmarks/spheres_benchmark.sh [build dir]     (default: build/, as Scripts/sortlast makes it)
# Runs, side by side in this one run, on adk_open.pdb and generated systems of
# 100k and 1M atoms: this plugin's MolecularSpheres (pvpython) and, from the
# optimized PyPI VTK (Benchmarks/optimized-vtk.sh), vtkGlyph3D + vtkSphereSource
# and vtkMoleculeToAtomBallFilter at the same maximum error (ours cold: fresh
# output memory every run, with and without MADV_POPULATE_WRITE, 1 and all
# threads; the tolerance mode at the same error; and, separately, warm:
# re-execution into the previous output's arrays); the error-versus-triangles
# table for icosphere levels 0..5 against VTK's UV sphere; and the per-mode
# World Tolerance sweep (icosphere / geodesic, inscribed / balanced) against
# the fewest-triangle UV sphere at each tolerance.
# Writes Benchmarks/results/spheres.md and spheres.json.
# SPHERES_BENCH_QUICK=1: adk_open.pdb and 6 tolerances only (a smoke run).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
build="${1:-$root/build}"
plugin="$build/lib/paraview-5.11/plugins/SortLast/SortLast.so"
[ -f "$plugin" ] || { echo "spheres_benchmark.sh: no plugin at $plugin (build first, or pass the build dir)" >&2; exit 1; }
PY="$("$here/optimized-vtk.sh")"
work="$(mktemp -d /tmp/sortlast-spheres-bench.XXXXXX)"
trap 'rm -rf "$work"' EXIT
bench="$here/spheres_bench.py"
# numpy: Debian's python3 (python3-numpy), which pvpython uses too.
sys_py=/usr/bin/python3
echo "== generating atoms" >&2
"$sys_py" "$bench" generate "$work"
# Two alternating rounds, so a burst of load on this shared machine hits both sides.
for round in 1 2; do
  echo "== round $round: ours, MolecularSpheres (pvpython, plugin $plugin)" >&2
  pvpython "$bench" ours "$work" "$plugin" 2>&1 | grep -v "^$" | grep -v "WARN" || true
  [ -f "$work/ours.json" ] || { echo "spheres_benchmark.sh: the pvpython step failed" >&2; exit 1; }
  echo "== round $round: anchors, optimized VTK ($PY)" >&2
  "$PY" "$bench" anchors "$work"
done
echo "== report" >&2
"$sys_py" "$bench" report "$work" "$here/results"
