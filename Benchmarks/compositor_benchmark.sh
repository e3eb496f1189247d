#!/usr/bin/env bash
# Compositing benchmark: the same per-rank images composited by
# vtkSortLastCompositor (pairwise tree, binary swap, dynamic pairing; full and
# sparse), by IceT configured as ParaView 5.11's vtkIceTCompositePass does, and
# the LIMIT (the same bytes over a bare MPI_Sendrecv + one streaming z-min),
# all in the same mpirun, at P = 2, 4, 8 and 1024^2, 2048^2, on two scenes
# (the demo molecule in the middle of the view, and zoomed to fill it).
#   Benchmarks/compositor_benchmark.sh [build-dir]      (default: build/)
# SORTLAST_BENCH_FRAMES (default 9) timed frames per method (median reported).
# Writes Benchmarks/results/compositor.json and compositor.md.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
[ -f "$build/CMakeCache.txt" ] || { echo "no CMake build in $build; configure/build first" >&2; exit 1; }
cmake --build "$build" --target compositor_bench >&2
bench="$build/bin/compositor_bench"
[ -x "$bench" ] || { echo "compositor_bench not built in $build" >&2; exit 1; }
frames="${SORTLAST_BENCH_FRAMES:-9}"
out="$here/Benchmarks/results"; mkdir -p "$out"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
for scene in molecular zoomed; do
  for size in 1024 2048; do
    for np in 2 4 8; do
      echo "compositor_benchmark: scene $scene, ${size}^2, P=$np" >&2
      python3 "$here/Testing/Scripts/sortlast_run.py" --mpi "$np" --timeout 900 -- \
        "$bench" --size "$size" --scene "$scene" --frames "$frames" \
        > "$tmp/$scene-$size-$np.jsonl"
    done
  done
done
# Experiment, not the launcher's setting: Open MPI's CMA single-copy mechanism
# (the launcher passes btl_vader_single_copy_mechanism none; CMA lets the
# receiver copy straight from the sender's memory). Same binary and frames,
# P = 2, 1024^2; the limit is measured under the same flags. Skip with
# SORTLAST_BENCH_CMA=0.
mkdir -p "$tmp/cma"
if [ "${SORTLAST_BENCH_CMA:-1}" = 1 ]; then
  for scene in molecular zoomed; do
    echo "compositor_benchmark: CMA experiment, scene $scene, 1024^2, P=2" >&2
    timeout 900 mpirun --allow-run-as-root --oversubscribe --bind-to none --mca btl self,vader \
      --mca btl_vader_single_copy_mechanism cma -np 2 \
      "$bench" --size 1024 --scene "$scene" --frames "$frames" --no-icet \
      > "$tmp/cma/$scene-1024-2.jsonl" || echo "compositor_benchmark: CMA run failed" >&2
  done
fi
python3 - "$tmp" "$out" "$(nproc)" "$frames" <<'PY'
import glob, json, os, subprocess, sys
tmp, out, cores, frames = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
rows = []
for f in sorted(glob.glob(os.path.join(tmp, "*.jsonl"))):
    for line in open(f):
        line = line.strip()
        if line.startswith("{"):
            rows.append(json.loads(line))
cpu = subprocess.run(["sh", "-c", "lscpu | grep 'Model name' | sed 's/.*: *//'"],
                     capture_output=True, text=True).stdout.strip()
configs = sorted({(r["scene"], r["size"], r["P"]) for r in rows},
                 key=lambda c: (c[0] != "molecular", c[1], c[2]))
summary = {"bytes_vs_icet": [], "time_vs_limit": [], "sparse_vs_full_bytes": []}
md = []
md.append("# Compositor benchmark: vtkSortLastCompositor vs IceT vs the machine's limit\n")
md.append("Command: `Benchmarks/compositor_benchmark.sh`. Machine: %s, %d cores; other engineers'"
          " builds and tests ran at the same time, so times are noisy: every ratio below compares"
          " numbers measured in the same mpirun, and each frame of a method is followed by its limit"
          " measurement, the ratio column is the median of those per-frame ratios. Median of %d"
          " frames (after one warm-up), time ="
          " max over ranks per frame. P > %d is OVERSUBSCRIBED (P = 4, 8 here): those times mostly"
          " measure the scheduler, bytes and messages are exact. Column 'best / best' = fastest frame"
          " of the method over fastest frame of its limit.\n" % (cpu, cores, frames, cores))
md.append("- bytes / msgs = the busiest rank's bytes and messages SENT inside the timed call, counted"
          " the same way for everyone by PMPI interposition (point-to-point payloads; a collective"
          " counts as one message of its send buffer; for IceT this equals its own ICET_BYTES_SENT)."
          " Ours include the 16-byte size-check / pairing control messages (dynamic pairing's first"
          " READY at P >= 4 in sparse mode: 528 bytes, with the rank's 64 x 64 coverage mask);"
          " sparse opaque pixels travel as 6 bytes (3-byte depth offset from the span's smallest"
          " depth + RGB; slSparseImage.h SparseOpaqueNear) where a span's depths lie within 2^24"
          " ordered steps, else 7 (session 9: always 7); full spans travel as two"
          " messages (colour, depth).\n"
          "- limit = the same bytes (busiest rank's max of sent and received) through one bare"
          " MPI_Sendrecv between rank pairs, all pairs at once, + one streaming 64-bit z-min over"
          " them, measured in the same run. It ignores round dependencies, so it is a lower bound"
          " no real algorithm reaches exactly. For sparse rows a second ratio adds one read pass"
          " over the rank's depth buffer (depth scan), which a sparse encoder without a bounds hint"
          " needs, measured after every frame as ImageRGBAZ::CountActivePixels (AVX-512 compare masks"
          " + popcount, 64 depths a step, chosen at run time; AVX2 or scalar on other CPUs) over a"
          " fresh copy of the rank's input made the way each frame's input is (the same cache state"
          " the compositor starts from): a read at the machine's speed, ~30 GB/s when the buffer is in"
          " cache (until session 8 it was a scalar std::count_if at ~6.6 GB/s over a buffer last"
          " touched long before, a generous floor). 'one-way limit' = the same bytes sent one way (odd rank to even rank, the"
          " pattern of a pairwise step) + the z-min, also measured after every frame."
          " 'root pass' (sparse rows without a hint only) = the pass rank 0 cannot skip there under"
          " the present result contract (every inactive pixel of its composite is the background in"
          " memory, and any of its pixels may be active or not canonical): 8 bytes per pixel of its"
          " image read (its depth, and its colour where inactive), timed as the compositor's own"
          " canonicalisation kernel (AVX-512 where the CPU has it) over a fresh canonical copy of rank 0's image after every frame; the"
          " column adds it to the limit (a model of the floor, not a target).\n"
          "- modes: full (whole colour + depth spans), sparse (active pixels + runs; the encoder"
          " scans the whole image), sparse+hint (the same with the image's bounds hint"
          " (slImage.h ImageBounds) set to the rectangle the rank drew into, the rectangle IceT"
          " gets as its bounds; a renderer may fill it, nothing requires it), sparse+canon (that hint"
          " plus ImageBounds::InsideCanonical: the inactive pixels inside the rectangle are the"
          " background too, so no rank canonicalises anything; true of these images, checked by"
          " ComputeBounds), sparse+bounded (no hint, like sparse, but with the opt-in result contract"
          " CompositeOptions::BoundedResult: rank 0's composite carries its rectangle and the pixels"
          " outside are the background by definition, so rank 0 canonicalises only inside it; a"
          " consumer that reads the whole image calls FillOutsideBounds first, as the hash here"
          " does, outside the timing). Same output bytes.\n"
          "- IceT: libIceTCore/IceTMPI of Debian's ParaView 5.11 (-O0), icetCompositeImage on the"
          " same buffers, strategy SEQUENTIAL + single-image AUTOMATIC, RGBA_UBYTE + FLOAT depth,"
          " COMPOSITE_ONE_BUFFER off, FLOATING_VIEWPORT on, per-rank bounds = the rank's active"
          " rectangle. IceT always compresses (it is sparse internally).\n"
          "- 'same bytes' = every variant of ours gave the identical composite (hash); 'IceT diff' ="
          " pixels where IceT's composite differs from ours.\n")
def mode_of(r):
    if not r["sparse"]:
        return "full"
    if r.get("bounded_result"):
        return "sparse+bounded"
    if r.get("inside_canonical"):
        return "sparse+canon"
    return "sparse+hint" if r.get("bounds_hint") else "sparse"
MODES = ("full", "sparse", "sparse+hint", "sparse+canon", "sparse+bounded")
for (scene, size, P) in configs:
    rs = [r for r in rows if (r["scene"], r["size"], r["P"]) == (scene, size, P)]
    icet = next((r for r in rs if r["method"] == "icet"), None)
    ours = [r for r in rs if r["method"] != "icet"]
    cov = ours[0].get("composite_active_fraction", 0) if ours else 0
    rcov = ours[0].get("rank_active_fraction_mean", 0) if ours else 0
    md.append("\n## %s, %d^2, P = %d%s\n" % (scene, size, P, " (oversubscribed)" if P > cores else ""))
    md.append("Active pixels: %.1f%% of the composite, %.1f%% of a rank's image on average.\n"
              % (100 * cov, 100 * rcov))
    md.append("| method | mode | ms | min ms | limit ms | ms / limit | best / best | ms / (limit + depth scan) |"
              " ms / one-way limit | ms / (limit + root pass) | bytes (busiest rank) | bytes / IceT | msgs | same bytes |")
    md.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in ours:
        mode = mode_of(r)
        # median over frames of (method / limit measured right after it)
        ratio_t = r.get("ratio_vs_limit", r["ms"] / r["limit_ms"] if r["limit_ms"] > 0 else float("nan"))
        ratio_b = r["bytes_max_rank"] / icet["bytes_max_rank"] if icet and icet["bytes_max_rank"] else float("nan")
        ratio_s = r.get("ratio_vs_limit_with_scan", float("nan")) if r["sparse"] else float("nan")
        ratio_1 = r.get("ratio_vs_oneway_limit", float("nan"))
        best = r.get("best_ratio_vs_limit", float("nan"))
        ratio_r = r.get("ratio_vs_limit_with_root_pass", 0) if mode == "sparse" else 0
        best_r = r.get("best_ratio_vs_limit_with_root_pass", 0) if mode == "sparse" else 0
        md.append("| %s | %s | %.2f | %.2f | %.2f | %.2f | %.2f | %s | %.2f | %s | %d | %.2f | %d | %s |" % (
            r["method"], mode, r["ms"], r.get("ms_min", float("nan")), r["limit_ms"], ratio_t, best,
            ("%.2f" % ratio_s) if r["sparse"] else "", ratio_1,
            ("%.2f (best %.2f)" % (ratio_r, best_r)) if ratio_r > 0 else "",
            r["bytes_max_rank"], ratio_b, r["msgs_max_rank"], "yes" if r["identical_to_first"] and r["ok"] else "NO"))
        summary["time_vs_limit"].append({"scene": scene, "size": size, "P": P, "method": r["method"],
                                         "mode": mode, "sparse": r["sparse"], "ratio": ratio_t,
                                         "best_ratio": best, "ratio_oneway": ratio_1,
                                         "ratio_with_scan": ratio_s if r["sparse"] else ratio_t,
                                         "ratio_with_root_pass": ratio_r if ratio_r > 0 else None,
                                         "best_ratio_with_root_pass": best_r if best_r > 0 else None})
        summary["bytes_vs_icet"].append({"scene": scene, "size": size, "P": P, "method": r["method"],
                                         "mode": mode, "sparse": r["sparse"], "ratio": ratio_b})
    if icet:
        md.append("| IceT (%s) | sparse | %.2f | %.2f | | | | | | | %d | 1.00 | %d | IceT diff: %d px |" % (
            "radix-kr" if icet["icet_single_image_strategy"] == "0x7001" else icet["icet_single_image_strategy"],
            icet["ms"], icet.get("ms_min", float("nan")), icet["bytes_max_rank"], icet["msgs_max_rank"],
            icet["pixels_differing_from_ours"]))
    for m in ("pairwise-tree", "binary-swap", "dynamic-pairing", "direct-send"):
        f = next((r for r in ours if r["method"] == m and mode_of(r) == "full"), None)
        s = next((r for r in ours if r["method"] == m and mode_of(r) == "sparse"), None)
        if f and s and s["bytes_max_rank"]:
            summary["sparse_vs_full_bytes"].append({"scene": scene, "size": size, "P": P, "method": m,
                "ratio_busiest": f["bytes_max_rank"] / s["bytes_max_rank"],
                "ratio_total": f["bytes_total"] / max(1, s["bytes_total"])})
    if icet:
        ms_ratios = ", ".join("%s %s %.2f" % (r["method"], mode_of(r), r["ms"] / icet["ms"]) for r in ours)
        md.append("\nTime / IceT time (IceT is -O0, so this proves little): " + ms_ratios + "\n")

def fmt(x):
    return "%.2f" % x
def med(v):
    v = sorted(v)
    return v[len(v) // 2] if v else float("nan")
md.append("\n## Targets\n")
bi = [b for b in summary["bytes_vs_icet"] if b["sparse"]]
md.append("- No more bytes than IceT at each P (busiest rank). Compare IceT with our SPARSE modes (IceT"
          " always compresses; our full modes move whole spans by design). Sparse variants: %d of %d"
          " configurations at or below IceT (worst ratio %s); full variants: worst %s." % (
              sum(1 for b in bi if b["ratio"] <= 1.0), len(bi), fmt(max(b["ratio"] for b in bi)),
              fmt(max(b["ratio"] for b in summary["bytes_vs_icet"] if not b["sparse"]))))
best = {}
for b in bi:
    k = (b["scene"], b["size"], b["P"])
    best[k] = min(best.get(k, 9e9), b["ratio"])
md.append("  Best sparse of ours per configuration / IceT: " + ", ".join(
    "%s %d^2 P=%d: %s" % (k[0], k[1], k[2], fmt(v)) for k, v in sorted(best.items())) + ".")
tl = [t for t in summary["time_vs_limit"] if t["P"] <= cores]
md.append("- Time within 1.5x of the limit (P <= %d, not oversubscribed): %d of %d within (median of"
          " per-frame ratios), %d of %d by best / best." % (
    cores, sum(1 for t in tl if t["ratio"] <= 1.5), len(tl),
    sum(1 for t in tl if t["best_ratio"] <= 1.5), len(tl)))
# The same count split by what the compositor is given: IceT gets each rank's
# active rectangle (its bounds), as our full and hinted modes do; the no-hint
# modes must find the active pixels themselves, a read the limit leaves out.
hinted = [t for t in tl if t["mode"] in ("full", "sparse+hint", "sparse+canon")]
unhinted = [t for t in tl if t["mode"] in ("sparse", "sparse+bounded")]
md.append("  By input: with a bounds hint or whole spans (full, sparse+hint, sparse+canon; IceT gets"
          " the same rectangles) %d of %d within 1.5x (worst %s); without a hint (sparse,"
          " sparse+bounded) %d of %d, %d of %d with the depth scan added (below)." % (
              sum(1 for t in hinted if t["ratio"] <= 1.5), len(hinted),
              fmt(max([t["ratio"] for t in hinted] or [float("nan")])),
              sum(1 for t in unhinted if t["ratio"] <= 1.5), len(unhinted),
              sum(1 for t in unhinted if t["ratio_with_scan"] <= 1.5), len(unhinted)))
md.append("\n  | scene | size | method | " + " | ".join("%s (median / best)" % m for m in MODES) + " |")
md.append("  |---|---|---|" + "---|" * len(MODES))
for (scene, size) in sorted({(t["scene"], t["size"]) for t in tl}, key=lambda k: (k[0] != "molecular", k[1])):
    for m in ("pairwise-tree", "binary-swap", "dynamic-pairing", "direct-send"):
        cells = []
        for mode in MODES:
            t = next((t for t in tl if (t["scene"], t["size"], t["method"], t["mode"]) == (scene, size, m, mode)), None)
            cells.append("%s / %s" % (fmt(t["ratio"]), fmt(t["best_ratio"])) if t else "")
        md.append("  | %s | %d^2 | %s | %s |" % (scene, size, m, " | ".join(cells)))
for mode in MODES:
    v = [t for t in tl if t["mode"] == mode]
    if v:
        md.append("\n  %s, P <= %d: median ratio %s, median best/best %s, median vs the one-way limit %s." % (
            mode, cores, fmt(med([t["ratio"] for t in v])), fmt(med([t["best_ratio"] for t in v])),
            fmt(med([t["ratio_oneway"] for t in v]))))
md.append("  With one read pass over the depth buffer added to the limit for sparse rows (finding"
          " the active pixels needs it without a hint): %d of %d within 1.5x." % (
              sum(1 for t in tl if t["ratio_with_scan"] <= 1.5), len(tl)))
tr = [t for t in tl if t["mode"] == "sparse" and t.get("ratio_with_root_pass")]
if tr:
    md.append("  Sparse without a hint, with the root's 8 B/px pass added to the limit (the floor model"
              " of that mode under the present result contract): %d of %d within 1.5x (median), %d of"
              " %d by best / best; ms / limit of the same rows: %s." % (
                  sum(1 for t in tr if t["ratio_with_root_pass"] <= 1.5), len(tr),
                  sum(1 for t in tr if t["best_ratio_with_root_pass"] <= 1.5), len(tr),
                  ", ".join("%s %d^2 %s %s" % (t["scene"], t["size"], t["method"], fmt(t["ratio"])) for t in tr)))
tlo = [t for t in summary["time_vs_limit"] if t["P"] > cores]
if tlo:
    md.append("  Oversubscribed (P > %d): %d of %d within 1.5x (median ratio %s)." % (
        cores, sum(1 for t in tlo if t["ratio"] <= 1.5), len(tlo),
        fmt(med([t["ratio"] for t in tlo]))))
sv = [s for s in summary["sparse_vs_full_bytes"] if s["scene"] == "molecular"]
md.append("- Sparse >= 3x fewer bytes than full on the molecular scene (busiest rank): %d of %d; "
          "ratios: %s." % (sum(1 for s in sv if s["ratio_busiest"] >= 3), len(sv),
                           ", ".join("%d^2 P=%d %s %s" % (s["size"], s["P"], s["method"], fmt(s["ratio_busiest"])) for s in sv)))
cma = []
for f in sorted(glob.glob(os.path.join(tmp, "cma", "*.jsonl"))):
    for line in open(f):
        line = line.strip()
        if line.startswith("{"):
            cma.append(json.loads(line))
if cma:
    md.append("\n## Experiment: Open MPI's CMA single copy (P = 2, 1024^2)\n")
    md.append("Not the launcher's setting (Testing/Scripts/sortlast_run.py passes"
              " btl_vader_single_copy_mechanism none): the same runs under mpirun with"
              " `--mca btl_vader_single_copy_mechanism cma`, which works in this container. The limit is"
              " measured under the same flags (a single copy makes it cheaper too). Beside it the"
              " launcher's rows from above.\n")
    md.append("| scene | method | mode | CMA ms | CMA min ms | CMA limit ms | CMA ms / limit | CMA best / best |"
              " none ms | none limit ms | none ms / limit |")
    md.append("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in cma:
        mode = mode_of(r)
        base = next((b for b in rows if (b["scene"], b["size"], b["P"], b["method"]) ==
                     (r["scene"], r["size"], r["P"], r["method"]) and b["method"] != "icet" and mode_of(b) == mode), None)
        md.append("| %s | %s | %s | %.2f | %.2f | %.2f | %.2f | %.2f | %s | %s | %s |" % (
            r["scene"], r["method"], mode, r["ms"], r["ms_min"], r["limit_ms"], r["ratio_vs_limit"],
            r["best_ratio_vs_limit"], "%.2f" % base["ms"] if base else "", "%.2f" % base["limit_ms"] if base else "",
            "%.2f" % base["ratio_vs_limit"] if base else ""))
json.dump({"rows": rows, "cma_rows": cma, "summary": summary, "cores": cores, "frames": frames},
          open(os.path.join(out, "compositor.json"), "w"), indent=1)
open(os.path.join(out, "compositor.md"), "w").write("\n".join(md) + "\n")
print("\n".join(md))
PY
