#!/usr/bin/env bash
# vtkSortLastRasterizer vs VTK + OpenGL (Mesa llvmpipe), same vtkRenderer
# (actors, camera, lights), 1024x1024, side by side in each run:
#   - molecules: the demo scene's 2232 atoms as 224-triangle UV spheres
#     (~490,000 triangles, per-point colours, point normals);
#   - isosurface: vtkFlyingEdges3D of sin+sin+sin (6 periods) on a 220^3 grid (~2M triangles).
# At 1 and 2 threads: LP_NUM_THREADS = our NumberOfThreads. With LP_NUM_THREADS=1
# llvmpipe still draws on a rasterizer thread besides the calling one (1.3-1.4
# cores of CPU), so each scene also runs once with LP_NUM_THREADS=0 (llvmpipe
# wholly on the calling thread) against our 1 thread: one thread each.
# Steady-state frames (geometry already uploaded / converted), median of --frames.
# Each row runs in SORTLAST_BENCH_PROCESSES separate processes (default 3),
# round robin over the rows (a burst of other processes' load on the shared
# machine falls on different rows); the row's ratios are the medians over its
# processes of each process's ratio (ours and llvmpipe measured in the same
# process), every process's ratios listed; its other columns are medians over
# the processes. (Interleaving llvmpipe and our frames in one process was
# tried: llvmpipe's frames evict our caches, ours +20-25% CPU.)
#   Benchmarks/rasterizer_benchmark.sh [build-dir]
# Builds the driver (rasterizer_benchmark) in build-dir (default: build/),
# writes Benchmarks/results/rasterizer.json and rasterizer.md.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
frames="${SORTLAST_BENCH_FRAMES:-9}"  # llvmpipe frames; ours: 5x (the driver's --our-frames default)
procs="${SORTLAST_BENCH_PROCESSES:-3}"
cmake --build "$build" --target rasterizer_benchmark >/dev/null
exe="$(find "$build" -name rasterizer_benchmark -type f -perm -u+x | head -n1)"
[ -n "$exe" ] || { echo "rasterizer_benchmark not built under $build" >&2; exit 1; }
out="$here/Benchmarks/results"; mkdir -p "$out"
tmp="$(mktemp -d)"
for p in $(seq "$procs"); do
  for scene in molecules isosurface; do
    # our threads:LP_NUM_THREADS
    for run in 1:1 1:0 2:2; do
      t=${run%:*}; lp=${run#*:}
      f="$tmp/$scene-$t-lp$lp-p$p"
      echo "== process $p of $procs: $scene, $t thread(s), LP_NUM_THREADS=$lp; load average $(cut -d' ' -f1-3 /proc/loadavg)" >&2
      cut -d' ' -f1 /proc/loadavg > "$f.load"
      LP_NUM_THREADS=$lp python3 "$here/Testing/Scripts/sortlast_run.py" --xvfb --timeout 1200 -- \
        "$exe" --scene "$scene" --threads "$t" --frames "$frames" | tee "$f.json" >&2
    done
  done
done
python3 - "$tmp" "$out" <<'PY'
import glob, json, os, statistics, subprocess, sys
tmp, out = sys.argv[1], sys.argv[2]
groups = {}
for f in sorted(glob.glob(os.path.join(tmp, "*.json"))):
    for line in open(f):
        line = line.strip()
        if line.startswith("{"):
            r = json.loads(line)
            lf = f[:-5] + ".load"
            r["load_average_before"] = float(open(lf).read()) if os.path.exists(lf) else None
            stem, proc = f[:-5].rsplit("-p", 1)
            r["process"] = int(proc)
            r["lp_num_threads"] = int(stem.rsplit("-lp", 1)[1])
            groups.setdefault((r["scene"], r["threads"], r["lp_num_threads"]), []).append(r)
if not groups:
    sys.exit("rasterizer_benchmark.sh: no driver output")
# One row per (scene, threads, LP_NUM_THREADS): its ratios are the medians of the
# per-process ratios; its other numbers the medians over the processes.
rows = []
for key, ps in groups.items():
    ps.sort(key=lambda r: r["process"])
    r = {}
    for k, v in ps[0].items():
        if isinstance(v, (int, float)) and not isinstance(v, bool) and k != "process":
            vals = [p[k] for p in ps if p.get(k) is not None]
            m = statistics.median(vals) if vals else None
            r[k] = int(round(m)) if isinstance(v, int) and m is not None else m
        else:
            r[k] = v
    del r["process"]
    r["processes"] = [{"process": p["process"], "load_average_before": p["load_average_before"],
                       "ours_ms": p["ours_ms"], "llvmpipe_ms": p["llvmpipe_ms"],
                       "ours_cpu_ms": p["ours_cpu_ms"], "llvmpipe_cpu_ms": p["llvmpipe_cpu_ms"],
                       "ratio_ours_over_llvmpipe": p["ours_ms"] / p["llvmpipe_ms"],
                       "cpu_ratio_ours_over_llvmpipe": p["ours_cpu_ms"] / p["llvmpipe_cpu_ms"],
                       "ours_cpu_frames_ms": p.get("ours_cpu_frames_ms"),
                       "hidden": p.get("hidden")} for p in ps]
    r["load_average_before"] = max(p["load_average_before"] for p in ps)
    rows.append(r)
# by scene, then our threads; the LP_NUM_THREADS=0 row after its 1-thread row
rows.sort(key=lambda r: (r["scene"], r["threads"], -r["lp_num_threads"]))
# Machine limits (../shared/notes/platform.md): ~18 GB/s read on one thread,
# 23-29 GB/s on two; scalar setup ~23 ns/triangle; setup + raster + z + Gouraud
# of 2-3 px triangles 60-76 ns (13-16 Mtri/s per core) before transform/lighting.
bw = {1: 18e9, 2: 26e9}
for r in rows:
    r["ratio_ours_over_llvmpipe"] = statistics.median(p["ratio_ours_over_llvmpipe"] for p in r["processes"])
    r["speedup_vs_llvmpipe"] = 1.0 / r["ratio_ours_over_llvmpipe"]
    r["mtri_per_s_per_core"] = r["triangles"] / (r["ours_ms"] * 1e-3) / r["threads"] / 1e6
    r["ns_per_triangle_core"] = r["ours_ms"] * 1e6 * r["threads"] / r["triangles"]
    # bytes a frame must at least touch: vertices (xyz + normal float, rgba) read,
    # indices read, the 8 MiB colour+depth image written once
    bytes_min = r["points"] * (12 + 12 + 4) + r["triangles"] * 12 + r["size"] ** 2 * 8
    r["min_bytes"] = bytes_min
    r["bandwidth_floor_ms"] = bytes_min / bw[r["threads"]] * 1e3
    r["target_met_tenth_of_llvmpipe"] = r["ratio_ours_over_llvmpipe"] <= 0.1
    r["target_met_10mtri_per_core"] = r["mtri_per_s_per_core"] >= 10
    # load-robust view: CPU time of the process per frame (all threads)
    r["cpu_ratio_ours_over_llvmpipe"] = statistics.median(p["cpu_ratio_ours_over_llvmpipe"] for p in r["processes"])
    r["mtri_per_cpu_s"] = r["triangles"] / (r["ours_cpu_ms"] * 1e-3) / 1e6
cpu = subprocess.run(["sh", "-c", "lscpu | grep 'Model name' | sed 's/.*: *//'"],
                     capture_output=True, text=True).stdout.strip()
json.dump({"cpu": cpu, "processes_per_row": len(rows[0]["processes"]), "runs": rows}, open(os.path.join(out, "rasterizer.json"), "w"), indent=1)
L = []
L.append("# Rasterizer benchmark: vtkSortLastRasterizer vs VTK + llvmpipe\n")
L.append(f"Command: `Benchmarks/rasterizer_benchmark.sh` (CPU: {cpu}). Same vtkRenderer, camera and "
         "lights for both; 1024x1024; steady-state frames (median); LP_NUM_THREADS = our threads. "
         "Ours = the whole vtkSortLastRasterizer::Render (scene read from the cache, transform, "
         "per-vertex shade, setup + clip + raster fused). llvmpipe = vtkRenderWindow::Render + "
         "WaitForCompletion (VTK's mapper at -O0 + Mesa). The machine is shared (other engineers "
         "build and benchmark): the 1-minute load average before each run is in the last column; "
         "absolute times are inflated by it, the ratio is measured side by side in one process. "
         f"Each row: {len(rows[0]['processes'])} processes (SORTLAST_BENCH_PROCESSES), run round robin over the rows; "
         "its ratios are the medians of the per-process ratios (all listed below), its times the "
         "medians over its processes; load = the highest of its processes' loads.\n")
L.append("| scene | threads | LP_NUM_THREADS | triangles | llvmpipe ms | ours ms (Gouraud) | flat | Phong | ours/llvmpipe | Mtri/s/core | "
         "transform | shade | setup | raster | convert | bandwidth floor ms | coverage disagree px | load |")
L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    L.append(f"| {r['scene']} | {r['threads']} | {r['lp_num_threads']} | {r['triangles']:.0f} | {r['llvmpipe_ms']:.1f} | "
             f"{r['ours_ms']:.1f} | {r['ours_flat_ms']:.1f} | {r['ours_phong_ms']:.1f} | {r['ratio_ours_over_llvmpipe']:.3f} | {r['mtri_per_s_per_core']:.1f} | "
             f"{r['transform_ms']:.1f} | {r['shade_ms']:.1f} | {r['setup_ms']:.1f} | {r['raster_ms']:.1f} | "
             f"{r['convert_ms']:.2f} | {r['bandwidth_floor_ms']:.2f} | {r['coverage_disagree_px']} / {r['covered_px']} | "
             f"{r['load_average_before']} |")
L.append("")
L.append("Per-process ratios ours/llvmpipe, wall (CPU), in the order run (each process measures both sides):")
L.append("")
L.append("| scene | threads | LP_NUM_THREADS | per-process wall ratio | per-process CPU ratio | median wall | median CPU | load before each |")
L.append("|---|---|---|---|---|---|---|---|")
for r in rows:
    ps = r["processes"]
    L.append(f"| {r['scene']} | {r['threads']} | {r['lp_num_threads']} | "
             + " ".join(f"{p['ratio_ours_over_llvmpipe']:.3f}" for p in ps) + " | "
             + " ".join(f"{p['cpu_ratio_ours_over_llvmpipe']:.3f}" for p in ps) + " | "
             f"{r['ratio_ours_over_llvmpipe']:.3f} | {r['cpu_ratio_ours_over_llvmpipe']:.3f} | "
             + " ".join(f"{p['load_average_before']}" for p in ps) + " |")
L.append("")
L.append("CPU time per frame (process CPU clock, all threads; less sensitive to the shared machine's load):")
L.append("")
L.append("| scene | threads | LP_NUM_THREADS | llvmpipe CPU ms | ours CPU ms | ours CPU ms per process (min / median / max of its frames) | page faults per frame | ours/llvmpipe (CPU) | Mtri per CPU-second |")
L.append("|---|---|---|---|---|---|---|---|---|")
def spread(p):
    x = sorted(p.get("ours_cpu_frames_ms") or [p["ours_cpu_ms"]])
    return f"{x[0]:.1f}/{x[len(x) // 2]:.1f}/{x[-1]:.1f}"
for r in rows:
    L.append(f"| {r['scene']} | {r['threads']} | {r['lp_num_threads']} | {r['llvmpipe_cpu_ms']:.1f} | {r['ours_cpu_ms']:.1f} | "
             + " ".join(spread(p) for p in r["processes"]) + f" | {r.get('ours_page_faults_per_frame', 0):.0f} | "
             f"{r['cpu_ratio_ours_over_llvmpipe']:.3f} | {r['mtri_per_cpu_s']:.1f} |")
L.append("")
L.append("Stages per triangle (Gouraud frame, ns per submitted triangle and thread: stage ms x threads / triangles); "
         "hidden = triangles the early depth test (HiZ, 8x8 tiles) skipped whole, of the rasterized (sorted frames also skip "
         "whole 32-triangle chunks behind the tiles before reading them: those are in neither column); "
         "order = the drawing order the rasterizer chose (reverse: last to first with GL_LESS, same image, "
         "when the triangle sequence runs away from the camera; sorted: 32-triangle chunks nearest first, "
         "tied pixels drawn again in submission order, same image); "
         "culled = NaN, zero-area and facing-culled triangles, among them the back faces of meshes made of closed "
         "convex surfaces (the molecules' atoms), which cannot be seen from outside and are culled when the whole "
         "mesh lies in front of the near plane (RasterOptions::CullHiddenBackfaces; same depth buffer, same image "
         "but at exact depth ties on silhouettes; llvmpipe draws them, VTK does not cull by default):")
L.append("")
L.append("| scene | threads | transform | shade | setup | raster | total | rasterized | hidden | culled | order |")
L.append("|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    if r["lp_num_threads"] != r["threads"]:
        continue  # our side of the LP_NUM_THREADS=0 run: the 1-thread row again
    k = 1e6 * r["threads"] / r["triangles"]
    L.append(f"| {r['scene']} | {r['threads']} | {r['transform_ms'] * k:.1f} | {r['shade_ms'] * k:.1f} | "
             f"{r['setup_ms'] * k:.1f} | {r['raster_ms'] * k:.1f} | {r['ours_ms'] * k:.1f} | {r['rasterized']} | "
             f"{r.get('hidden', 0)} ({100.0 * r.get('hidden', 0) / max(1, r['rasterized']):.0f} %) | "
             f"{r.get('culled', 0)} | "
             f"{'sorted' if r.get('sorted') else ('reverse' if r.get('reversed') else 'forward')} |")
L.append("")
L.append("Stage columns are the Gouraud frame's (ms). The core fuses setup and raster; the setup "
         "column is the median of extra frames that run the setup once more alone (MeasureSetup), "
         "raster = the fused pass minus it. LP_NUM_THREADS=1 still gives llvmpipe its "
         "calling thread (vertex work, setup) plus one rasterizer thread; LP_NUM_THREADS=0 "
         "rows run llvmpipe on the calling thread alone, one thread against our one.")
L.append("")
L.append("Our frames: 5x llvmpipe's count per process (--our-frames), interleaved with llvmpipe's (each llvmpipe "
         "frame followed by 5 of ours, so both sides sample the same seconds), medians. Their spread: "
         "this VM has slow periods, seconds long, in which our frame's CPU time grows 30-100 % (session 10, "
         "raster11: calibration loops run between our frames, a dependent integer chain, 8 independent chains and "
         "random reads in a 1 MiB table, were 17 %, 20-35 % and 20-50 % slower at the same moments; a memory hog "
         "on the other core did not reproduce it; in that study the isosurface frames outside those periods took "
         "43-46 ms of CPU in every process, with or without ASLR). "
         "The rasterizer's large per-vertex arrays are 2 MiB aligned, huge-page-advised mappings (slLargeBuffer.h: "
         "~2 % less CPU, paired frames in one process); a frame allocates nothing (page faults per frame above).")
L.append("")
L.append("Targets: ours <= 1/10 of llvmpipe's frame time; >= 10 M small triangles/s per core.")
for r in rows:
    L.append(f"- {r['scene']} x{r['threads']} (LP_NUM_THREADS={r['lp_num_threads']}): {r['speedup_vs_llvmpipe']:.2f}x faster than llvmpipe "
             f"(target 10x: {'met' if r['target_met_tenth_of_llvmpipe'] else 'NOT met'}); "
             f"{r['mtri_per_s_per_core']:.1f} Mtri/s/core = {r['ns_per_triangle_core']:.0f} ns per triangle-core "
             f"(target 10: {'met' if r['target_met_10mtri_per_core'] else 'NOT met'}; platform.md's "
             f"setup+raster-only figure is 60-76 ns); the memory-bandwidth floor of the frame is "
             f"{r['bandwidth_floor_ms']:.2f} ms ({r['bandwidth_floor_ms'] / r['ours_ms'] * 100:.0f}% of ours); "
             f"by CPU time {r['mtri_per_cpu_s']:.1f} Mtri per CPU-second, "
             f"{1 / r['cpu_ratio_ours_over_llvmpipe']:.2f}x less CPU than llvmpipe.")
open(os.path.join(out, "rasterizer.md"), "w").write("\n".join(L) + "\n")
print("\n".join(L))
PY
rm -rf "$tmp"
