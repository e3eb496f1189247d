"""End-to-end frame time: SortLastRenderView against the stock RenderView
(IceT + llvmpipe) on the same pipeline and camera path, in one pvbatch run.

mpirun -np N pvbatch view_frame.py --scene molecules|isosurface --frames F --json OUT
Threads per rank for both renderers: cores / N (LP_NUM_THREADS must be set
to the same by the caller; view_benchmark.sh does).
"""
import argparse
import json
import os
import time

from paraview.simple import *
import sortlast_testing as slt

ap = argparse.ArgumentParser()
ap.add_argument("--scene", default="molecules")
ap.add_argument("--frames", type=int, default=10)
ap.add_argument("--size", type=int, default=1024)
ap.add_argument("--threads", type=int, default=1)
ap.add_argument("--json", required=True)
a = ap.parse_args()
slt.load_plugin(globals())
rank, ranks = slt.rank_info()

if a.scene == "molecules":
    # 2232 atoms x 224 triangles = 499,968 triangles (the anchor in platform.md)
    src = Glyph(Input=SortLastDemoScene(NumberOfAtoms=2232), GlyphType="Sphere",
                ScaleArray=["POINTS", "radius"], ScaleFactor=2.0, GlyphMode="All Points")
    src.GlyphType.ThetaResolution = 16
    src.GlyphType.PhiResolution = 9
else:
    wav = Wavelet(WholeExtent=[-100, 100, -100, 100, -100, 100])
    src = Contour(Input=wav, ContourBy=["POINTS", "RTData"], Isosurfaces=[157.0],
                  ComputeNormals=1)
src.UpdatePipeline()
triangles = src.GetDataInformation().GetNumberOfCells()


def setup(view):
    view.ViewSize = [a.size, a.size]
    view.OrientationAxesVisibility = 0
    Show(src, view)
    ResetCamera(view)
    Render(view)  # first frame: geometry upload / conversion, not timed


def timed_render(view):
    t0 = time.perf_counter()
    Render(view)
    slt.finish_frame(view)  # both views timed until the image is readable
    return 1000.0 * (time.perf_counter() - t0)


def paired_frames(views, frames, statistics=None, block=6):
    """Frame times (ms), one list per view, of `frames` orbiting renders each.
    The views take turns in blocks of `block` frames over the same camera
    angles, so a change of the machine's load (it is shared) falls on all of
    them alike. Each block starts with one untimed frame: the first render
    after another window's costs a context switch (measured: the empty
    SortLast frame 1.5 ms alone, 5-9 ms right after a stock frame), which a
    user with one view does not pay. With `statistics` (a list) also the last
    view's FrameStatistics of each timed frame."""
    cams = [v.GetActiveCamera() for v in views]
    times = [[] for _ in views]
    step = 360.0 / frames
    for first in range(0, frames, block):
        n = min(block, frames - first)
        for k, (v, cam) in enumerate(zip(views, cams)):
            Render(v)  # the switch-in frame, at the last angle
            for i in range(n):
                cam.Azimuth(step)
                times[k].append(timed_render(v))
                if statistics is not None and k == len(views) - 1:
                    v.UpdatePropertyInformation()
                    statistics.append(json.loads(v.GetProperty("FrameStatistics").GetData()))
    return times


med = lambda t: sorted(t)[len(t) // 2]
stock = CreateView("RenderView")
setup(stock)
view = CreateView("SortLastRenderView")
view.RasterizerThreads = a.threads
setup(view)
frames_stats = []
t_stock, t_sl = paired_frames([stock, view], a.frames, frames_stats)
SaveScreenshot(slt.temp_path("bench_stock_%s_np%d.png" % (a.scene, ranks)), stock)
SaveScreenshot(slt.temp_path("bench_sortlast_%s_np%d.png" % (a.scene, ranks)), view)
# The floor: the same views and size with nothing visible (ParaView's own
# per-frame work, clear, blit; for SortLast also the empty pass).
Hide(src, stock)
Hide(src, view)
empty_stats = []
t_stock_empty, t_sl_empty = paired_frames([stock, view], a.frames, empty_stats)
Delete(stock)
stats = frames_stats[-1]
pair_ratios = [s / k for s, k in zip(t_sl, t_stock)]


def stage(stats_list, key, reduce=max):
    v = stats_list[0][key]
    return med([reduce(s[key]) if isinstance(v, list) else s[key] for s in stats_list])


if rank == 0:
    out = {"scene": a.scene, "ranks": ranks, "triangles": triangles, "size": a.size,
           "threads_per_rank": a.threads, "frames": a.frames,
           "stock_ms_median": med(t_stock), "sortlast_ms_median": med(t_sl),
           "stock_ms": t_stock, "sortlast_ms": t_sl,
           "ratio_sortlast_over_stock": med(t_sl) / med(t_stock),
           # the same from frame pairs (SortLast / stock at the same angle,
           # a few frames apart): less sensitive to a load change mid-run
           "pair_ratio_median": med(pair_ratios),
           # medians over the frames of the pass's own stages (max over ranks)
           "pass_ms_median": stage(frames_stats, "total_ms"),
           "raster_ms_median": stage(frames_stats, "raster_ms"),
           "composite_ms_median": stage(frames_stats, "composite_ms"),
           "push_ms_median": stage(frames_stats, "push_ms"),
           # the rasterizer's stages: each the median over frames of its max over ranks
           "raster_stages_ms_median": {k: stage(frames_stats, k) for k in
                                       ("convert_ms", "transform_ms", "shade_ms", "fill_ms")},
           "hidden_triangles_median": stage(frames_stats, "hidden_triangles", sum),
           "stock_empty_ms_median": med(t_stock_empty),
           "sortlast_empty_ms_median": med(t_sl_empty),
           "sortlast_empty_pass_ms_median": stage(empty_stats, "total_ms"),
           "last_frame_statistics": stats}
    with open(a.json, "w") as f:
        json.dump(out, f, indent=1)
    print("%s np=%d %d triangles %dx%d: stock %.1f ms, SortLast %.1f ms (pass %.1f), ratio %.3f;"
          " median of the frame pairs' ratios %.3f; empty frame: stock %.1f ms, SortLast %.1f ms" %
          (a.scene, ranks, triangles, a.size, a.size, med(t_stock), med(t_sl),
           out["pass_ms_median"], med(t_sl) / med(t_stock), med(pair_ratios), med(t_stock_empty), med(t_sl_empty)))
