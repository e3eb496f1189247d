#!/usr/bin/env bash
# Every benchmark, one command, and the report:
#   Benchmarks/run_all.sh [build-dir] [--quick] [--skip-components]
# build-dir (default: build/) is built first when it holds no plugin.
# Full: ~15 minutes on the 2-core machine; --quick: ~5 minutes (fewer frames and
# ranks, smaller tops, the component benchmarks not re-run: the report then
# shows their last result files marked as NOT measured in this run).
# --skip-components: the suite's own measurements only (same marking).
# Writes, in the repository: Benchmarks/results/REPORT.md, suite.json,
# suite_scaling.csv, suite_trade.csv, suite_growth.csv, figure3_speedup.png,
# figure4_ranks.png, pareto.png, growth.png; the component benchmarks write
# their own results/<name>.md/.json. Step logs: the raw directory printed at the end.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
build="$root/build"
quick=0
components=1
for arg in "$@"; do
  case "$arg" in
    --quick) quick=1 ;;
    --skip-components) components=0 ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
    *) build="$arg" ;;
  esac
done
build="$(realpath -m "$build")"
plugin="$build/lib/paraview-5.11/plugins/SortLast/SortLast.so"
# Build first, so the binaries match the commit the report names. A failed build (someone
# mid-edit in a shared tree) with an older plugin present: carry on, the report says so.
[ -f "$build/CMakeCache.txt" ] || cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release || exit 1
build_log="$(mktemp /tmp/sortlast-suite-build.XXXXXX)"
if cmake --build "$build" -j"$(nproc)" > "$build_log" 2>&1; then build_status="ok"
else build_status="FAILED (see $build_log); the benchmarks ran the previous build"; fi
[ -f "$plugin" ] || { echo "run_all.sh: no plugin at $plugin" >&2; cat "$build_log" >&2; exit 1; }

out="$root/Benchmarks/results"; mkdir -p "$out"
raw="$(mktemp -d /tmp/sortlast-suite.XXXXXX)"
steps="$raw/steps.jsonl"
cmdline="Benchmarks/run_all.sh $*"
started="$(date -u '+%Y-%m-%d %H:%M:%S')"
echo "run_all.sh: raw results and logs in $raw" >&2

# ---- machine and versions (the report prints them)
{
  echo "== lscpu"; lscpu
  echo "== nproc"; nproc
  echo "== free"; free -m
  echo "== loadavg"; cat /proc/loadavg
  echo "== uname"; uname -a
  echo "== paraview"; dpkg-query -W paraview python3-paraview 2>/dev/null; pvbatch --version 2>&1 | head -n1
  echo "== vtk wheel"; PY="$("$here/optimized-vtk.sh" 2>/dev/null)" && "$PY" -c "import vtk; print(vtk.vtkVersion.GetVTKVersion())"
  echo "== compiler"; grep -E '^CMAKE_CXX_COMPILER:|^CMAKE_BUILD_TYPE:|^CMAKE_CXX_FLAGS_RELEASE:' "$build/CMakeCache.txt"
  c="$(grep '^CMAKE_CXX_COMPILER:' "$build/CMakeCache.txt" | cut -d= -f2)"; "${c:-c++}" --version | head -n1
  echo "== mpi"; mpirun --version 2>&1 | head -n1
  echo "== build"; echo "$build: cmake --build $build_status; plugin built $(date -u -r "$plugin" '+%Y-%m-%d %H:%M:%S') UTC"
  echo "== git"; git -C "$root" rev-parse HEAD; git -C "$root" status --porcelain -- . | head -n 20
} > "$raw/machine.txt" 2>&1

export SORTLAST_PLUGIN="$plugin" PYTHONPATH="$root/Testing/Python"
step() { python3 "$here/report/step.py" "$steps" "$@"; }
pvb="$here/report/pvb.sh"  # pvb.sh NP TIMEOUT args: the suite driver in pvbatch on NP ranks

if [ "$quick" = 1 ]; then
  ranks_list="1 2 4 8"; frames=3; ref_level=3; max_tri=1e6; max_size=2048
else
  ranks_list="1 2 4 6 8 16"; frames=7; ref_level=4; max_tri=1e7; max_size=4096
fi

# ---- 1. Figure 3: strong scaling, measured (oversubscribed above 2 ranks) ...
for n in $ranks_list; do
  extra=()
  [ "$n" = 4 ] && extra=(--rank-images "$raw/figure4")
  step "scaling_np$n" 900 "$raw/scaling_np$n.log" -- "$pvb" "$n" 800 --mode scaling \
    --frames "$frames" --threads 1 --json "$raw/scaling_np$n.json" "${extra[@]}"
done
# ... and each rank's piece rasterized alone on one core (the projected curve).
for n in $ranks_list; do
  [ "$n" = 1 ] && continue
  step "piece_of$n" 600 "$raw/piece_of$n.log" -- "$pvb" 1 500 --mode piece --pieces "$n" \
    --frames "$frames" --json "$raw/piece_of$n.json"
done

# ---- 4. accuracy-speed trade (2 ranks: one core each, nothing oversubscribed)
step trade 900 "$raw/trade.log" -- "$pvb" 2 800 --mode trade --threads 1 \
  --ref-level "$ref_level" --frames "$frames" --tmp "$raw/trade" --json "$raw/trade.json"

# ---- 5. growth with work (1 rank, 1 thread)
step growth 900 "$raw/growth.log" -- "$pvb" 1 800 --mode growth --threads 1 \
  --frames "$frames" --max-triangles "$max_tri" --max-size "$max_size" --json "$raw/growth.json"

# ---- a first report now (so a run stopped during the component benchmarks still leaves one)
rpy=/usr/bin/python3
"$rpy" -c "import matplotlib" 2>/dev/null || rpy=python3
report() {
  "$rpy" "$here/report/make_report.py" --raw "$raw" --results "$out" --root "$root" \
    --command "$cmdline" --started "$started" --quick "$quick" --components "$components" > "$raw/report.log" 2>&1
}
report || echo "run_all.sh: the report generator failed, see $raw/report.log" >&2

# ---- 3. the component benchmarks (their anchors side by side in their own runs)
# Budget: these five take ~10-15 minutes together; each is stopped at its timeout (the
# report then says so and shows that benchmark's previous result file, marked).
if [ "$components" = 1 ] && [ "$quick" = 0 ]; then
  export SORTLAST_BENCH_FRAMES=5
  step view_benchmark 720 "$raw/view_benchmark.log" -- "$here/view_benchmark.sh" "$build"
  step rasterizer_benchmark 240 "$raw/rasterizer_benchmark.log" -- "$here/rasterizer_benchmark.sh" "$build"
  step compositor_benchmark 360 "$raw/compositor_benchmark.log" -- "$here/compositor_benchmark.sh" "$build"
  step isosurface_benchmark 360 "$raw/isosurface_benchmark.log" -- "$here/isosurface_benchmark.sh" "$build"
  step spheres_benchmark 720 "$raw/spheres_benchmark.log" -- "$here/spheres_benchmark.sh" "$build"
fi

# ---- the report, with the component results
report
rc=$?
[ "$rc" = 0 ] || echo "run_all.sh: the report generator failed, see $raw/report.log" >&2
echo "run_all.sh: report $out/REPORT.md (raw: $raw)" >&2
exit $rc
