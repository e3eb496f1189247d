#!/usr/bin/env bash
# Isosurface benchmark: our marching cubes (core and ParaView filter) vs
# vtkFlyingEdges3D / vtkSynchronizedTemplates3D / vtkMarchingCubes of the
# optimized PyPI VTK, side by side, 1 and 2 threads, 256^3 / 512^3 analytic
# fields and the glycine density. Writes Benchmarks/results/isosurface.{md,json}.
#   Benchmarks/isosurface_benchmark.sh [BUILD_DIR (default ./build)] [--quick]
# Builds nothing: BUILD_DIR must hold a build of this project (bin/isosurface_core_bench,
# the plugin). Takes a few minutes (512^3 needs ~3 GiB).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../build}"
shift || true
PY=$("$here/optimized-vtk.sh")
exec "$PY" "$here/isosurface_benchmark.py" "$build" "$@"
