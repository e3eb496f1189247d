#!/usr/bin/env bash
# End-to-end frame time of the SortLast view vs the stock RenderView (IceT +
# llvmpipe), same pipeline and camera path, side by side in each run:
# a 500k-triangle molecular scene and a large isosurface, 1024x1024, np 1 and 2.
# Each configuration runs SORTLAST_VIEW_RUNS times (default 3), each a pvbatch
# process of its own (on this VM a burst of a few seconds can make one run's
# rasterizer ~50% slower); a row is the run with the median ratio (the higher
# middle one of an even count), all runs listed.
#   Benchmarks/view_benchmark.sh [build-dir]
# Writes Benchmarks/results/view.json and view.md.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
plugin="$(find "$build" -name SortLast.so | head -n1)"
[ -n "$plugin" ] || { echo "no SortLast.so under $build; build first" >&2; exit 1; }
out="$here/Benchmarks/results"; mkdir -p "$out"
tmp="$(mktemp -d)"
cores=$(nproc)
runs="${SORTLAST_VIEW_RUNS:-3}"
frames="${SORTLAST_VIEW_FRAMES:-36}" # per view and run (a quick check: fewer)
# runs outermost: a load change during the benchmark falls on every configuration
for run in $(seq 1 "$runs"); do
  for scene in molecules isosurface; do
    for np in 1 2; do
      threads=$(( cores / np > 0 ? cores / np : 1 ))
      SORTLAST_PLUGIN="$plugin" PYTHONPATH="$here/Testing/Python" SORTLAST_TEMP_DIR="$tmp" \
      LP_NUM_THREADS=$threads \
        python3 "$here/Testing/Scripts/sortlast_run.py" --xvfb --mpi "$np" --timeout 1200 -- \
        pvbatch --force-offscreen-rendering "$here/Benchmarks/view_frame.py" \
          --scene "$scene" --frames "$frames" --threads "$threads" --json "$tmp/$scene-$np-run$run.json"
    done
  done
done
python3 - "$tmp" "$out" <<'PY'
import glob, json, os, platform, subprocess, sys
tmp, out = sys.argv[1], sys.argv[2]
# One row per (scene, np): the run whose ratio is the median of its runs (all
# its columns from that one run), with every run's ratio beside it.
groups = {}
for f in sorted(glob.glob(os.path.join(tmp, "*.json"))):
    r = json.load(open(f))
    groups.setdefault((r["scene"], r["ranks"]), []).append(r)
rows = []
for key in sorted(groups):
    runs = sorted(groups[key], key=lambda r: r["ratio_sortlast_over_stock"])
    row = dict(runs[len(runs) // 2])  # with an even count the higher of the two middle runs
    row["runs"] = [{k: r[k] for k in ("ratio_sortlast_over_stock", "pair_ratio_median",
                                      "sortlast_ms_median", "stock_ms_median")} for r in runs]
    row["runs_ratio_max"] = runs[-1]["ratio_sortlast_over_stock"]
    rows.append(row)
json.dump(rows, open(os.path.join(out, "view.json"), "w"), indent=1)
cpu = subprocess.run(["sh", "-c", "lscpu | grep 'Model name' | sed 's/.*: *//'"],
                     capture_output=True, text=True).stdout.strip()
with open(os.path.join(out, "view.md"), "w") as f:
    f.write("# SortLast view vs stock RenderView (IceT + llvmpipe): end-to-end frame time\n\n")
    f.write("Command: `Benchmarks/view_benchmark.sh`. Machine: %s, %d cores. %d runs of each configuration, each"
            " its own pvbatch process (runs outermost); a row is the run with the median ratio, the"
            " ratios of all runs in the last column. Per run: median of %d frames (each configuration),"
            " camera orbiting, both views in the same pvbatch run taking turns in blocks of 6 frames over"
            " the same camera angles (a load change falls on both; each block starts with one"
            " untimed frame, the switch from the other view's window), each frame timed from Render() until"
            " its image is readable (a one-pixel read-back after Render(): the SortLast view does"
            " not present offscreen windows, the stock view does); threads per rank = cores/np"
            " for both (LP_NUM_THREADS and RasterizerThreads). 1-minute load average at the end:"
            " %.1f (above 2 = other jobs shared the 2 cores; trust the ratios more than the"
            " times).\n\n" % (cpu, os.cpu_count(), len(rows[0]["runs"]) if rows else 0,
               rows[0].get("frames", 36) if rows else 0, os.getloadavg()[0]))
    f.write("| scene | np | triangles | image | stock ms | SortLast ms | SortLast/stock | target | pairs' median ratio |"
            " SortLast pass ms | raster ms | composite ms | push ms (method) | outside the pass ms |"
            " empty frame: stock ms | empty frame: SortLast ms | floor/stock | all runs' ratios |\n")
    f.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        f.write("| %s | %d | %d | %d^2 | %.1f | %.1f | %.3f | <= 0.100 %s | %.3f | %.1f | %.1f | %.1f | %.2f (%s)"
                " | %.1f | %.1f | %.1f | %.3f | %s |\n" % (
            r["scene"], r["ranks"], r["triangles"], r["size"], r["stock_ms_median"],
            r["sortlast_ms_median"], r["ratio_sortlast_over_stock"],
            "met" if r["ratio_sortlast_over_stock"] <= 0.1 else "NOT met", r["pair_ratio_median"],
            r["pass_ms_median"], r["raster_ms_median"], r["composite_ms_median"],
            r["push_ms_median"], r["last_frame_statistics"].get("push_method", "?"),
            r["sortlast_ms_median"] - r["pass_ms_median"],
            r["stock_empty_ms_median"], r["sortlast_empty_ms_median"],
            r["sortlast_empty_ms_median"] / r["stock_ms_median"],
            " ".join("%.3f" % x["ratio_sortlast_over_stock"] for x in r["runs"])))
    f.write("\nSortLast/stock = median SortLast frame / median stock frame (the target's ratio);"
            " pairs' median ratio = the median over camera angles of SortLast's frame / the stock"
            " frame at the same angle (a few frames apart), which a load change mid-run moves less.\n")
    f.write("\nColumns: pass/raster/composite/push are medians over the frames of the view's"
            " FrameStatistics (max over ranks; composite_ms of a rank includes waiting for its"
            " partners); 'outside the pass' = SortLast frame - pass (ParaView's per-frame work,"
            " the camera pass's clear; the SortLast view does not present an offscreen window,"
            " the stock view's frame includes presenting it). 'empty frame' = the same view,"
            " size and camera path with the geometry hidden: the view's per-frame floor in this"
            " ParaView; floor/stock = SortLast's empty frame / the stock frame, the best ratio"
            " reachable with a free rasterizer and compositor.\n")
    f.write("\nThe rasterizer's stages in the same frames (medians, max over ranks, ms):"
            " convert (reading the VTK scene; cached), transform, shade (per-vertex lighting),"
            " fill (setup + rasterization + pixel shading); hidden = triangles dropped by the"
            " hierarchical z test (sum over ranks).\n\n")
    f.write("| scene | np | convert | transform | shade | fill | hidden triangles |\n")
    f.write("|---|---|---|---|---|---|---|\n")
    for r in rows:
        st = r.get("raster_stages_ms_median", {})
        f.write("| %s | %d | %.2f | %.2f | %.2f | %.2f | %d |\n" % (
            r["scene"], r["ranks"], st.get("convert_ms", float("nan")),
            st.get("transform_ms", float("nan")), st.get("shade_ms", float("nan")),
            st.get("fill_ms", float("nan")), r.get("hidden_triangles_median", -1)))
print(open(os.path.join(out, "view.md")).read())
PY
rm -rf "$tmp"
