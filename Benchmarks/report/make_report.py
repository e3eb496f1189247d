"""Benchmark report generator (called by Benchmarks/run_all.sh).

    python3 make_report.py --raw RAWDIR --results Benchmarks/results --root REPO
        --command CMD --started UTC --quick 0|1 --components 0|1

Reads the suite's raw measurements (RAWDIR: steps.jsonl, machine.txt,
scaling_np*.json, piece_of*.json, trade.json, growth.json, figure4/) and the
component benchmarks' result files (results/<name>.json), and writes
results/REPORT.md, suite.json, suite_scaling.csv, suite_trade.csv,
suite_growth.csv, figure3_speedup.png, figure4_ranks.png, pareto.png and
growth.png. Everything printed comes from files of this run, except component
results whose benchmark did not run in it: those are marked as such.
"""
import argparse
import csv
import glob
import json
import math
import os
import re
import time

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--raw", required=True)
ap.add_argument("--results", required=True)
ap.add_argument("--root", required=True)
ap.add_argument("--command", default="Benchmarks/run_all.sh")
ap.add_argument("--started", default="")
ap.add_argument("--quick", type=int, default=0)
ap.add_argument("--components", type=int, default=1)
a = ap.parse_args()
raw, res = a.raw, a.results


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def median(v):
    v = sorted(x for x in v if x == x)
    if not v:
        return float("nan")
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def f1(x, nd=1):
    if x is None or (isinstance(x, float) and (math.isnan(x) or math.isinf(x))):
        return "-"
    return ("%%.%df" % nd) % x


steps = []
if os.path.exists(os.path.join(raw, "steps.jsonl")):
    with open(os.path.join(raw, "steps.jsonl")) as f:
        steps = [json.loads(line) for line in f if line.strip()]
step = {s["name"]: s for s in steps}
machine_txt = open(os.path.join(raw, "machine.txt")).read() if os.path.exists(
    os.path.join(raw, "machine.txt")) else ""


def section(name):
    m = re.search(r"== %s\n(.*?)(?=\n== |\Z)" % re.escape(name), machine_txt, re.S)
    return m.group(1).strip() if m else ""


lscpu = section("lscpu")


def lscpu_field(k):
    m = re.search(r"^%s:\s*(.*)$" % re.escape(k), lscpu, re.M)
    return m.group(1).strip() if m else "?"


mem = re.search(r"^Mem:\s+(\d+)", section("free"), re.M)
mem_gib = int(mem.group(1)) / 1024.0 if mem else float("nan")
cores = int(section("nproc") or os.cpu_count() or 1)
suite = {"command": a.command, "started_utc": a.started, "quick": bool(a.quick),
         "machine": {"cpu": lscpu_field("Model name"), "nproc": cores,
                     "memory_gib": mem_gib, "sockets": lscpu_field("Socket(s)"),
                     "threads_per_core": lscpu_field("Thread(s) per core")},
         "steps": steps}
md = []
W = md.append


def step_note(name):
    s = step.get(name)
    if not s:
        return "not run"
    return "rc %d, %.0f s, load %.1f -> %.1f (%s-%s UTC)" % (
        s["rc"], s["seconds"], s["load_before"], s["load_after"], s["start_utc"], s["end_utc"])


# ===================================================================== 1. scaling
scaling = {}
for p in glob.glob(os.path.join(raw, "scaling_np*.json")):
    d = load(p)
    if d:
        scaling[d["ranks"]] = d
pieces = {}
for p in glob.glob(os.path.join(raw, "piece_of*.json")):
    d = load(p)
    if d:
        pieces[d["pieces"]] = d


def frame_crit(s):
    return max(r + c for r, c in zip(s["raster_ms"], s["composite_ms"]))


rows3 = []
bw = None  # effective compositing throughput measured at np=2 (bytes/ms)
bw_ms = None
if 2 in scaling and scaling[2]["stats"]:
    # min over ranks of composite_ms: the rank that finished rasterizing last waits for
    # nobody, so its compositing time is the transfer + merge alone (the other rank's
    # composite_ms also holds the wait for it, and the ranks' frames start skewed).
    tails, moved = [], []
    for s in scaling[2]["stats"]:
        tails.append(min(s["composite_ms"]))
        moved.append(max(a_ + b_ for a_, b_ in zip(s["bytes_sent"], s["bytes_received"])))
    bw_ms = min(tails)  # the best frame: the least disturbed by other jobs on the machine
    if bw_ms > 0:
        bw = median(moved) / bw_ms
for n in sorted(scaling):
    d = scaling[n]
    st = d["stats"]
    if not st:
        continue
    row = {"ranks": n, "triangles": d["triangles"], "size": d["size"],
           "oversubscribed": n > cores,
           "wall_ms": median(d["wall_ms"]),
           "crit_ms": median([frame_crit(s) for s in st]),
           "raster_max_ms": median([max(s["raster_ms"]) for s in st]),
           "raster_mean_ms": median([sum(s["raster_ms"]) / n for s in st]),
           "composite_tail_ms": median([frame_crit(s) - max(s["raster_ms"]) for s in st]),
           "composite_max_ms": median([max(s["composite_ms"]) for s in st]),
           "bytes_moved_busiest": median([max(x + y for x, y in zip(s["bytes_sent"], s["bytes_received"]))
                                          for s in st]),
           "bytes_sent_total": median([sum(s["bytes_sent"]) for s in st]),
           "messages_busiest": max(max(s["messages"]) for s in st),
           "algorithm": {0: "pairwise tree", 1: "binary swap", 2: "dynamic pairing",
                         3: "direct send"}.get(st[-1].get("algorithm"), str(st[-1].get("algorithm"))), "sparse": st[-1].get("sparse"),
           "triangles_per_rank_min": min(st[-1]["triangles"]),
           "triangles_per_rank_max": max(st[-1]["triangles"])}
    if d.get("cpu_ms") and d.get("pids_found") == n:
        cpu = np.array(d["cpu_ms"])  # frames x ranks
        row["cpu_ms_per_rank_max"] = float(cpu.sum(axis=0).max() / len(cpu))
        row["cpu_ms_all_ranks"] = float(cpu.sum() / len(cpu))
    else:
        row["cpu_ms_per_rank_max"] = row["cpu_ms_all_ranks"] = float("nan")
    # projected: each rank on its own core
    if n == 1:
        row["proj_raster_ms"] = row["raster_max_ms"]
    elif n in pieces:
        row["proj_raster_ms"] = max(median(r["raster_ms"]) for r in pieces[n]["rows"])
        row["piece_triangles_max"] = max(r["triangles"] for r in pieces[n]["rows"])
    else:
        row["proj_raster_ms"] = float("nan")
    if n == 1:
        row["proj_composite_ms"] = row["composite_tail_ms"]
    elif bw:
        row["proj_composite_ms"] = row["bytes_moved_busiest"] / bw
    else:
        row["proj_composite_ms"] = float("nan")
    # n = 1 needs no model: its projection is its measured critical path
    row["proj_ms"] = row["crit_ms"] if n == 1 else row["proj_raster_ms"] + row["proj_composite_ms"]
    rows3.append(row)
if rows3 and rows3[0]["ranks"] == 1:
    r1 = rows3[0]
    for r in rows3:
        r["speedup_wall"] = r1["wall_ms"] / r["wall_ms"]
        r["speedup_crit"] = r1["crit_ms"] / r["crit_ms"]
        r["speedup_proj"] = r1["crit_ms"] / r["proj_ms"] if r["proj_ms"] == r["proj_ms"] else float("nan")
        r["speedup_cpu"] = (r1["cpu_ms_per_rank_max"] / r["cpu_ms_per_rank_max"]
                            if r["cpu_ms_per_rank_max"] == r["cpu_ms_per_rank_max"] else float("nan"))
suite["figure3"] = {"rows": rows3, "composite_bytes_per_ms_np2": bw, "composite_ms_np2": bw_ms}

if rows3 and "speedup_wall" in rows3[0]:
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8))
    ns = [r["ranks"] for r in rows3]
    ax.plot(ns, ns, "k:", label="ideal")
    ax.plot(ns, [r["speedup_wall"] for r in rows3], "o-", label="measured wall (Render on rank 0)")
    ax.plot(ns, [r["speedup_crit"] for r in rows3], "s-", label="measured critical path max(raster+composite)")
    ax.plot(ns, [r["speedup_proj"] for r in rows3], "^--", label="projected: one core per rank")
    ax.axvspan(cores + 0.01, max(ns) + 0.5, color="0.9", zorder=0)
    ax.text(cores + 0.3, 0.45 * max(ns), "oversubscribed: more ranks\nthan the %d cores" % cores, fontsize=8)
    ax.set_xlabel("ranks n")
    ax.set_ylabel("speedup T(1) / T(n)")
    ax.set_title("Figure 3: %d triangles, %d^2, 1 rasterizer thread/rank" %
                 (rows3[0]["triangles"], rows3[0]["size"]))
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    x = np.arange(len(ns))
    w = 0.38
    bx.bar(x - w / 2, [r["raster_max_ms"] for r in rows3], w, label="measured raster (max rank)", color="tab:blue")
    bx.bar(x - w / 2, [r["composite_tail_ms"] for r in rows3], w,
           bottom=[r["raster_max_ms"] for r in rows3], label="measured compositing tail", color="tab:orange")
    bx.bar(x + w / 2, [r["proj_raster_ms"] for r in rows3], w, label="projected raster", color="tab:blue",
           alpha=0.45, hatch="//")
    bx.bar(x + w / 2, [r["proj_composite_ms"] for r in rows3], w,
           bottom=[r["proj_raster_ms"] for r in rows3], label="projected compositing", color="tab:orange",
           alpha=0.45, hatch="//")
    bx.set_xticks(x)
    bx.set_xticklabels([str(n) for n in ns])
    bx.set_xlabel("ranks n (left bar measured, right bar projected)")
    bx.set_ylabel("ms per frame (critical path)")
    bx.legend(fontsize=8)
    bx.set_title("split: rasterization and compositing")
    fig.tight_layout()
    fig.savefig(os.path.join(res, "figure3_speedup.png"), dpi=110)
    plt.close(fig)

# ===================================================================== 2. figure 4
fig4_dir = os.path.join(raw, "figure4")
fig4 = False
if all(os.path.exists(os.path.join(fig4_dir, n)) for n in
       ["rank0.png", "rank1.png", "rank2.png", "rank3.png", "composite.png"]):
    names = ["rank0.png", "rank1.png", "rank2.png", "rank3.png", "composite.png"]
    titles = ["rank 0", "rank 1", "rank 2", "rank 3", "composite (rank 0)"]
    fig, axs = plt.subplots(1, 5, figsize=(20, 4.4))
    for axx, n, t in zip(axs, names, titles):
        img = plt.imread(os.path.join(fig4_dir, n))
        if img.ndim == 3 and img.shape[2] == 4:
            rgb = img[..., :3] * img[..., 3:4] + 0.12 * (1 - img[..., 3:4])  # alpha 0 = background
            img = rgb
        axx.imshow(img)
        axx.set_title(t)
        axx.axis("off")
    fig.suptitle("Figure 4: each rank's image and the composite (np = 4, SortLastDemoScene x-slabs)")
    fig.tight_layout()
    fig.savefig(os.path.join(res, "figure4_ranks.png"), dpi=90)
    plt.close(fig)
    fig4 = True

# ===================================================================== 4. trade
trade = load(os.path.join(raw, "trade.json"))
suite["trade"] = trade
if trade:
    rows = [r for r in trade["rows"] if r["knob"] != "reference"]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    markers = {"sphere level": "o", "shading": "s", "compositing": "D", "image reduction": "v"}
    for knob in ["sphere level", "shading", "compositing", "image reduction"]:
        rr = [r for r in rows if r["knob"] == knob]
        if rr:
            ax.scatter([r["frame_ms"] for r in rr], [max(r["err_mean"], 1e-3) for r in rr],
                       marker=markers[knob], s=50, label=knob)
            for r in rr:
                if r.get("same_as"):
                    continue
                ax.annotate(r["label"].replace("shading ", "").replace(" compositing", ""),
                            (r["frame_ms"], max(r["err_mean"], 1e-3)), fontsize=7,
                            xytext=(4, 3), textcoords="offset points")
    stock = [r for r in rows if r["stock"]]
    for r in stock:
        ax.scatter([r["frame_ms"]], [max(r["err_mean"], 1e-3)], marker="*", s=120, color="k",
                   label="stock RenderView (llvmpipe), level %d" % r["level"])
    pts = sorted((r["frame_ms"], max(r["err_mean"], 1e-3)) for r in rows if not r["stock"])
    front, best = [], float("inf")
    for t, e in pts:
        if e < best:
            front.append((t, e))
            best = e
    if front:
        ax.step([p[0] for p in front], [p[1] for p in front], "k--", where="post", alpha=0.4,
                label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("frame time, ms (np=%d, 1 thread/rank, median)" % trade["ranks"])
    ax.set_ylabel("mean per-pixel error vs reference (0-255; 0 drawn at 1e-3)")
    ax.set_title("accuracy-speed trade: reference = level %d + Phong, %d^2" %
                 (trade["ref_level"], trade["size"]))
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(res, "pareto.png"), dpi=110)
    plt.close(fig)

# ===================================================================== 5. growth
growth = load(os.path.join(raw, "growth.json"))
suite["growth"] = growth
fits = {}


def fit(xs, ys):
    if len(xs) < 2:
        return float("nan"), float("nan")
    k, c = np.polyfit(np.log(xs), np.log(ys), 1)
    return float(k), float(c)


if growth:
    gt = [r for r in growth["triangles_rows"] if "skipped" not in r]
    gs = [r for r in growth["size_rows"] if "skipped" not in r]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8))
    for key, lab, mk in (("frame_ms", "frame (Render wall)", "o-"), ("raster_ms", "rasterization", "s--")):
        if gt:
            xs = [r["triangles"] for r in gt]
            ys = [r[key] for r in gt]
            k, c = fit(xs, ys)
            fits["triangles_" + key] = k
            # also the exponent over the top half (where the per-frame constant matters least)
            if len(xs) >= 4:
                fits["triangles_" + key + "_top"] = fit(xs[len(xs) // 2:], ys[len(ys) // 2:])[0]
            ax.loglog(xs, ys, mk, label="%s: exponent %.2f" % (lab, k))
        if gs:
            xs = [r["size"] ** 2 for r in gs]
            ys = [r[key] for r in gs]
            k, c = fit(xs, ys)
            fits["pixels_" + key] = k
            if len(xs) >= 4:
                fits["pixels_" + key + "_top"] = fit(xs[len(xs) // 2:], ys[len(ys) // 2:])[0]
            bx.loglog(xs, ys, mk, label="%s: exponent %.2f" % (lab, k))
    ax.set_xlabel("triangles (MolecularSpheres level 2, %d^2)" % growth["size"])
    ax.set_ylabel("ms")
    ax.set_title("frame time vs triangles (1 rank, 1 thread)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    bx.set_xlabel("pixels (image side 256 .. 4096; %s triangles)" % (gs[0]["triangles"] if gs else "?"))
    bx.set_ylabel("ms")
    bx.set_title("frame time vs image size (1 rank, 1 thread)")
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(os.path.join(res, "growth.png"), dpi=110)
    plt.close(fig)
    growth["fits"] = fits

# ===================================================================== 3. components
start_epoch = time.mktime(time.strptime(a.started, "%Y-%m-%d %H:%M:%S")) - time.timezone \
    if a.started else 0


def component(name, stepname):
    """(data, note): the result file and whether it was measured in this run."""
    path = os.path.join(res, name + ".json")
    d = load(path)
    s = step.get(stepname)
    if d is None:
        return None, "no result file %s.json" % name
    mtime = os.path.getmtime(path)
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(mtime))
    if s and s["rc"] == 0 and mtime >= start_epoch:
        return d, "measured in this run (%s)" % step_note(stepname)
    why = "not run in this run (--quick or --skip-components)" if not s else \
        "its step FAILED in this run (%s%s)" % (step_note(stepname),
                                                 "; rc 124 = stopped at its timeout" if s["rc"] == 124 else "")
    return d, "NOT measured in this run: %s; numbers below are from the file written %s" % (why, when)


comp_rows = []   # (what, ours, anchor, ratio text, note)
comp_notes = {}
view, note = component("view", "view_benchmark")
comp_notes["view"] = note
if view:
    for r in view:
        comp_rows.append(("view: %s np=%d, %d tris, %d^2" % (r["scene"], r["ranks"], r["triangles"], r["size"]),
                          "SortLast %.1f ms" % r["sortlast_ms_median"],
                          "stock RenderView (IceT+llvmpipe) %.1f ms" % r["stock_ms_median"],
                          "%.3f" % r["ratio_sortlast_over_stock"] +
                          (" (median run; runs: %s)" % " ".join("%.3f" % x["ratio_sortlast_over_stock"]
                                                                for x in r["runs"]) if r.get("runs") else ""),
                          "view"))
ras, note = component("rasterizer", "rasterizer_benchmark")
comp_notes["rasterizer"] = note
if ras:
    for r in ras["runs"]:
        comp_rows.append(("rasterizer: %s, %d thread(s), LP_NUM_THREADS=%d, %d tris" %
                          (r["scene"], r["threads"], r.get("lp_num_threads", r["threads"]), r["triangles"]),
                          "%.1f ms (CPU %.1f)" % (r["ours_ms"], r.get("ours_cpu_ms", float("nan"))),
                          "VTK+llvmpipe %.1f ms (CPU %.1f)" % (r["llvmpipe_ms"], r.get("llvmpipe_cpu_ms", float("nan"))),
                          "%.3f (CPU %.3f)" % (r["ratio_ours_over_llvmpipe"], r.get("cpu_ratio_ours_over_llvmpipe", float("nan"))),
                          "rasterizer"))
comp, note = component("compositor", "compositor_benchmark")
comp_notes["compositor"] = note
if comp:
    byk = {}
    for r in comp["rows"]:
        byk.setdefault((r["scene"], r["size"], r["P"]), []).append(r)
    for (scene, size, P), rr in sorted(byk.items()):
        ice = [r for r in rr if r["method"] == "icet"]
        if not ice:
            comp_rows.append(("compositor: %s %d^2 P=%d" % (scene, size, P), "-", "IceT did not run",
                              "-", "compositor"))
            continue
        ice = ice[0]
        mine = [r for r in rr if r["method"] != "icet" and r.get("ok", True)]
        if not mine:
            continue
        best = min(mine, key=lambda r: r["ms"])
        comp_rows.append(("compositor: %s %d^2 P=%d%s" % (scene, size, P, " (oversubscribed)" if P > cores else ""),
                          "%s%s %.1f ms, %.2f MB" % (best["method"], " sparse" if best["sparse"] else "",
                                                     best["ms"], best["bytes_max_rank"] / 1e6),
                          "IceT %.1f ms, %.2f MB" % (ice["ms"], ice["bytes_max_rank"] / 1e6),
                          "time %.3f, bytes %.3f" % (best["ms"] / ice["ms"],
                                                     best["bytes_max_rank"] / max(1, ice["bytes_max_rank"])),
                          "compositor"))
iso, note = component("isosurface", "isosurface_benchmark")
comp_notes["isosurface"] = note
if iso:
    byk = {}
    for r in iso["results"]:
        byk.setdefault((r["dataset"], r["threads"]), {})[r["filter"]] = r
    for (ds, th), m in sorted(byk.items()):
        fe = m.get("vtkFlyingEdges3D")
        for f in ("sortlast filter (pvpython)", "sortlast core"):
            if f in m and fe:
                comp_rows.append(("isosurface: %s, %d thread(s), %s" % (ds, th, f),
                                  "%.1f ms (CPU %.1f)" % (m[f]["ms"], m[f]["cpu_ms"]),
                                  "vtkFlyingEdges3D (PyPI VTK) %.1f ms (CPU %.1f)" % (fe["ms"], fe["cpu_ms"]),
                                  "%.3f (CPU %.3f)" % (m[f]["ms"] / fe["ms"], m[f]["cpu_ms"] / fe["cpu_ms"]),
                                  "isosurface"))
sph, note = component("spheres", "spheres_benchmark")
comp_notes["spheres"] = note
if sph:
    for s in sph["systems"]:
        ms = s["methods"]
        ours = ms.get("ours (all threads)")
        for k, v in ms.items():
            if k.startswith("ours") or not ours:
                continue
            comp_rows.append(("spheres: %s (%d atoms), same max error" % (s["name"], s["atoms"]),
                              "MolecularSpheres %.1f ms, %.1f Mtri/s" % (1000 * ours["seconds"], ours["tri_per_s"] / 1e6),
                              "%s (PyPI VTK) %.1f ms, %.1f Mtri/s" % (k, 1000 * v["seconds"], v["tri_per_s"] / 1e6),
                              "time %.3f" % (ours["seconds"] / v["seconds"]), "spheres"))
suite["components"] = {"rows": comp_rows, "notes": comp_notes}

# ===================================================================== the report
W("# SortLast benchmark report\n")
total = sum(s["seconds"] for s in steps)
W("Generated by `%s` (%s run), started %s UTC, benchmark steps took %.1f min in all. "
  "Every figure and table below was measured in this run, except where a section says NOT "
  "measured in this run.\n" % (a.command, "QUICK" if a.quick else "full", a.started, total / 60))
W("## Machine and versions\n")
W("- CPU: %s; `nproc` = %d (sockets %s, threads per core %s); memory %.1f GiB." % (
    lscpu_field("Model name"), cores, lscpu_field("Socket(s)"), lscpu_field("Thread(s) per core"), mem_gib))
loads = [s["load_before"] for s in steps] + [s["load_after"] for s in steps]
if loads:
    W("- Machine load: 1-minute load average %.1f .. %.1f during the steps (per step below). "
      "On %d cores a load above %d means other jobs (other engineers' builds and benchmarks) "
      "shared the CPUs: absolute times are inflated; ratios measured in one process or one run "
      "are the comparable numbers." % (min(loads), max(loads), cores, cores))
pv = section("paraview").splitlines()
W("- ParaView: %s." % "; ".join(x.strip() for x in pv if x.strip()))
W("- Optimized VTK (PyPI wheel, the filter anchors): %s." % (section("vtk wheel") or "not available"))
comp_lines = section("compiler").splitlines()
W("- Compiler / build: %s." % "; ".join(x.strip() for x in comp_lines if x.strip()))
W("- MPI: %s." % section("mpi"))
if section("build"):
    W("- Build used: %s." % section("build"))
git = section("git").splitlines()
W("- git commit: `%s`%s." % (git[0] if git else "?",
                            " (working tree had uncommitted changes: %d files)" % (len(git) - 1) if len(git) > 1 else ""))
W("- Kernel: `%s`.\n" % section("uname"))
W("<details><summary>lscpu</summary>\n\n```\n%s\n```\n</details>\n" % lscpu)

W("## What was oversubscribed, what was modelled\n")
W("- The machine has %d cores. Runs with more than %d MPI ranks (scaling at n > %d; the compositor "
  "benchmark at P > %d) are OVERSUBSCRIBED: the ranks time-share the cores, so their wall times "
  "mostly measure the scheduler. For them the report gives the measured wall time, the per-rank CPU "
  "time, the measured critical path, and a PROJECTED time (below, exactly how). Bytes and messages "
  "are exact counts at every n." % (cores, cores, cores, cores))
W("- Modelled (not measured): the projected Figure 3 curve, and image reduction (the frame is "
  "rendered at 1/2 and 1/4 of the side and upscaled by pixel replication in numpy; ParaView's own "
  "interactive image reduction is not involved). Everything else is measured.\n")

# ---- figure 3
W("## 1. Figure 3: strong scaling, ~500,000 triangles of molecular spheres\n")
if rows3 and "speedup_wall" in rows3[0]:
    r1 = rows3[0]
    W("Scene: `SortLastDemoScene(NumberOfAtoms=2232)` (the generator packs %d atoms) -> `Glyph` "
      "spheres of 224 triangles (theta 16, phi 9) = **%d triangles**, %d^2, "
      "`SortLastRenderView` with %s compositing (%s), `RasterizerThreads=1` on every rank; pieces are the "
      "demo scene's x-slabs (1/n of the atoms each). Camera fixed (nudged +-0.5 degree per frame so "
      "each frame renders), median of %d frames after 2 untimed ones.\n" % (
          r1["triangles"] // 224, r1["triangles"], r1["size"], r1["algorithm"],
          "sparse" if r1["sparse"] else "full", scaling[1]["frames"]))
    W("![figure 3](figure3_speedup.png)\n")
    W("| n | over-subscribed | wall ms | speedup (wall) | critical path ms | speedup (crit) | raster max ms | "
      "compositing tail ms | CPU ms/frame, busiest rank | CPU ms/frame, all ranks | busiest rank bytes moved | msgs | "
      "projected raster ms | projected compositing ms | projected ms | projected speedup |")
    W("|" + "---|" * 16)
    for r in rows3:
        W("| %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %.2f MB | %d | %s | %s | %s | %s |" % (
            r["ranks"], "yes" if r["oversubscribed"] else "no", f1(r["wall_ms"]), f1(r["speedup_wall"], 2),
            f1(r["crit_ms"]), f1(r["speedup_crit"], 2), f1(r["raster_max_ms"]), f1(r["composite_tail_ms"]),
            f1(r["cpu_ms_per_rank_max"]), f1(r["cpu_ms_all_ranks"]), r["bytes_moved_busiest"] / 1e6,
            r["messages_busiest"], f1(r["proj_raster_ms"]), f1(r["proj_composite_ms"]),
            f1(r["proj_ms"]), f1(r["speedup_proj"], 2)))
    W("")
    W("How each column was obtained:")
    W("- **wall**: `time.perf_counter()` around `Render(view)` and a one-pixel read-back (sortlast_testing.finish_frame: the frame is timed until its image is readable, for every view alike) on rank 0 (pvbatch runs the script on "
      "rank 0; the frame is collective), so it includes ParaView's per-frame work outside the render pass.")
    W("- **critical path**: per frame, max over ranks of `raster_ms + composite_ms` from the view's "
      "FrameStatistics (composite_ms of a rank includes waiting for its partners); **raster max** = max "
      "over ranks of raster_ms; **compositing tail** = critical path - raster max. Each rank's clock "
      "starts when ITS pass starts, and ParaView starts the satellites' frames later than rank 0's, "
      "so rank 0's composite_ms (and with it the critical path and the tail) also holds that start "
      "skew and any descheduling: an upper bound on the compositing cost, not the cost.")
    W("- **CPU ms/frame**: utime+stime of every rank's pvbatch process from /proc (read by rank 0 "
      "before and after each Render; 10 ms clock ticks, averaged over the frames). Open MPI ranks "
      "poll while waiting, so CPU time includes spinning; it bounds the work, it is not a core-count-free time.")
    W("- **projected** (a model of 'one core per rank'): projected raster(n) = max over r of the "
      "median raster_ms of piece r of n rendered ALONE in a 1-rank pvbatch with 1 rasterizer thread "
      "(the demo scene's own `UpdatePiece(r, n)` slab, glyphed the same way, in the whole scene's "
      "camera; step `piece_of<n>`), so no other rank competes for its core. Projected compositing(n) = "
      "busiest rank's bytes (sent + received, exact, from the n-rank run) / B, where B = %s "
      "bytes/ms is the effective compositing throughput measured at n = 2 (not oversubscribed): "
      "median busiest-rank bytes over the smallest min-over-ranks composite_ms of its frames (%s ms: the "
      "rank that finished rasterizing last waits for nobody, so its composite_ms is transfer + "
      "merge alone, and the best frame is the one least disturbed by other jobs); it includes "
      "encode and z-merge work per byte. Message latency is not modelled separately. Projected speedup = "
      "critical path at n = 1 / projected(n). Neither part includes ParaView's per-frame overhead "
      "outside the pass (wall - critical path at n = 1: %s ms)." % (
          f1(bw / 1.0 if bw else None, 0), f1(bw_ms, 1), f1(r1["wall_ms"] - r1["crit_ms"])))
    W("- Per-rank triangles at n = %d: %d .. %d (static x-slab decomposition, no load balancing)." % (
        rows3[-1]["ranks"], rows3[-1]["triangles_per_rank_min"], rows3[-1]["triangles_per_rank_max"]))
    W("")
else:
    W("NOT measured: the 1-rank scaling run failed or did not run (%s).\n" % step_note("scaling_np1"))
W("Steps: " + "; ".join("%s: %s" % (k, step_note(k)) for k in sorted(step) if
                        k.startswith("scaling") or k.startswith("piece")) + "\n")

# ---- figure 4
W("## 2. Figure 4: the four ranks' images and the composite\n")
if fig4:
    W("From the n = 4 scaling run, one extra frame with `RankImageDirectory` set (rank images "
      "before compositing, composite on rank 0; transparent background drawn dark grey).\n")
    W("![figure 4](figure4_ranks.png)\n")
else:
    W("NOT produced: the n = 4 run did not write rank0..3.png + composite.png (%s).\n" %
      step_note("scaling_np4"))

# ---- components
W("## 3. Side by side: SortLast against its anchors\n")
W("Each ratio is ours / anchor (below 1 = SortLast faster), both measured in the same run of the "
  "component benchmark, which is one command of its own (`Benchmarks/<name>_benchmark.sh`, full "
  "tables in `Benchmarks/results/<name>.md`). run_all.sh runs them with `SORTLAST_BENCH_FRAMES=5` "
  "(compositor, rasterizer) to stay within the time budget; each has a timeout, and a benchmark "
  "stopped by it is reported as such.\n")
for name in ("view", "rasterizer", "compositor", "isosurface", "spheres"):
    W("- **%s**: %s" % (name, comp_notes.get(name, "?")))
W("")
if trade:
    st = [r for r in trade["rows"] if r["stock"]]
    g = [r for r in trade["rows"] if r["label"] == "shading Gouraud"]
    if st and g:
        W("In-suite anchor, measured in THIS run (section 4's run, np = %d, 1 rasterizer thread per "
          "rank, llvmpipe threads as the environment gives): SortLastRenderView Gouraud %.1f ms vs "
          "stock RenderView %.1f ms on %d triangles at %d^2: ratio **%.3f**.\n" % (
              trade["ranks"], g[0]["frame_ms"], st[0]["frame_ms"], g[0]["triangles"], trade["size"],
              g[0]["frame_ms"] / st[0]["frame_ms"]))
if comp_rows:
    W("| what | SortLast | anchor | ratio ours/anchor |")
    W("|---|---|---|---|")
    for what, ours, anc, ratio, src in comp_rows:
        tag = "" if comp_notes[src].startswith("measured in this run") else " (not this run)"
        W("| %s%s | %s | %s | %s |" % (what, tag, ours, anc, ratio))
    W("")
W("IceT is built -O0 by Debian (platform notes), so the compositor is also compared with bytes and "
  "with the machine's MPI limit in `compositor.md`.\n")

# ---- trade
W("## 4. The accuracy-speed trade\n")
if trade:
    W("Scene: SortLastDemoScene(NumberOfAtoms=%d) -> MolecularSpheres (Fixed Level), %d^2, "
      "SortLastRenderView on np = %d (1 rasterizer thread per rank, not oversubscribed), median of "
      "%d frames. Reference: level %d + Phong shading, full size, sparse compositing. Error: per "
      "pixel, max over R,G,B of |image - reference| (0-255) on the saved screenshot, whole image; "
      "mean, 99th percentile and max over pixels. Unless the row says otherwise: level %d, Gouraud, "
      "sparse, full size.\n" % (trade["atoms"], trade["size"], trade["ranks"], trade["frames"],
                               trade["ref_level"], trade["base_level"]))
    W("![pareto](pareto.png)\n")
    W("| knob | setting | triangles | frame ms | raster ms (max rank) | composite ms (max rank) | "
      "err mean | err p99 | err max |")
    W("|---|---|---|---|---|---|---|---|---|")
    for r in trade["rows"]:
        W("| %s | %s | %d | %s | %s | %s | %.3f | %.0f | %.0f |" % (
            r["knob"], r["label"], r["triangles"], f1(r["frame_ms"]), f1(r.get("raster_ms")),
            f1(r.get("composite_ms")), r["err_mean"], r["err_p99"], r["err_max"]))
    W("| depth precision | - | - | - | - | - | - | - | - |")
    W("")
    W("- **depth precision**: no knob exists: the rasterizer and compositor keep float32 depth "
      "only (as IceT), so there is nothing to trade and no row is measured.")
    W("- **sphere tolerance**: the levels are MolecularSpheres' Fixed Level; World / Screen "
      "Tolerance modes pick one of these same levels from a tolerance, so the level rows cover them.")
    W("- **sparse vs full compositing**: the same image by design (the error columns check it), "
      "the time and bytes differ.")
    W("- **image reduction**: MODELLED as described above (render small, upscale by replication).")
    W("- The stock RenderView row is the OpenGL (llvmpipe) image of the same level-%d geometry "
      "against the same reference: the error a user already accepts from the stock view." % trade["base_level"])
    W("")
else:
    W("NOT measured: %s.\n" % step_note("trade"))
W("Step: %s\n" % step_note("trade"))

# ---- growth
W("## 5. Growth with work\n")
if growth:
    W("1 rank, 1 rasterizer thread, SortLastRenderView (Gouraud, sparse). Triangle count: "
      "SortLastDemoScene with atoms = target/320 -> MolecularSpheres level 2 (320 triangles per atom), "
      "camera reset to the scene, %d^2 (the box grows with the atoms, so triangles get smaller on "
      "screen as they get more numerous). Image size: the ~500k-triangle glyph scene at 256^2 .. "
      "4096^2. Exponents: least-squares slope of log(ms) on log(triangles) or log(pixels), over all "
      "points and over the upper half of the points ('top').\n" % growth["size"])
    W("![growth](growth.png)\n")
    W("| target triangles | triangles | filter ms (first update) | first frame ms | frame ms | raster ms | composite ms |")
    W("|---|---|---|---|---|---|---|")
    for r in growth["triangles_rows"]:
        if "skipped" in r:
            W("| %.3g | NOT measured: %s (time cap of this run) | | | | | |" % (r["target"], r["skipped"]))
        else:
            W("| %.3g | %d | %s | %s | %s | %s | %s |" % (r["target"], r["triangles"], f1(r["filter_ms"]),
                                                      f1(r["first_frame_ms"]), f1(r["frame_ms"]),
                                                      f1(r["raster_ms"]), f1(r["composite_ms"], 2)))
    W("")
    W("| image | triangles | frame ms | raster ms | composite ms |")
    W("|---|---|---|---|---|")
    for r in growth["size_rows"]:
        if "skipped" in r:
            W("| %d^2 | NOT measured: %s | | | |" % (r["size"], r["skipped"]))
        else:
            W("| %d^2 | %d | %s | %s | %s |" % (r["size"], r["triangles"], f1(r["frame_ms"]),
                                               f1(r["raster_ms"]), f1(r["composite_ms"], 2)))
    W("")
    W("Fitted exponents: " + ", ".join("%s %.2f" % (k, v) for k, v in sorted(fits.items())) + ".\n")
else:
    W("NOT measured: %s.\n" % step_note("growth"))
W("Step: %s\n" % step_note("growth"))

W("## Steps of this run\n")
W("| step | rc | seconds | load before | load after | UTC |")
W("|---|---|---|---|---|---|")
for s in steps:
    W("| %s | %d%s | %.0f | %.1f | %.1f | %s-%s |" % (s["name"], s["rc"], " (timed out)" if s["rc"] == 124 else "",
                                                   s["seconds"], s["load_before"], s["load_after"],
                                                   s["start_utc"], s["end_utc"]))
W("")
W("Raw per-frame data: `suite.json` (everything above), `suite_scaling.csv`, `suite_trade.csv`, "
  "`suite_growth.csv`. Drivers: `Benchmarks/report/suite_frame.py` (pvbatch), "
  "`Benchmarks/report/make_report.py` (this report).\n")

with open(os.path.join(res, "REPORT.md"), "w") as f:
    f.write("\n".join(md))
with open(os.path.join(res, "suite.json"), "w") as f:
    json.dump({"summary": suite, "raw_scaling": scaling, "raw_pieces": pieces}, f, indent=1, default=str)


def write_csv(name, rows):
    if not rows:
        return
    keys = []
    for r in rows:
        for k in r:
            if k not in keys and not isinstance(r[k], (list, dict)):
                keys.append(k)
    with open(os.path.join(res, name), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})


write_csv("suite_scaling.csv", rows3)
write_csv("suite_trade.csv", trade["rows"] if trade else [])
if growth:
    write_csv("suite_growth.csv", [dict(r, sweep="triangles") for r in growth["triangles_rows"]] +
              [dict(r, sweep="size") for r in growth["size_rows"]])
print("\n".join(md))
