"""SortLastRenderView against the stock RenderView, and its edge cases.

Runs in pvbatch (any -np) or, with $SORTLAST_SERVER_PORT set, as a pvpython
client of a pvserver. Checks, each against an independent reference:
- the SortLast image of a scene equals the stock RenderView's (IceT/llvmpipe
  in parallel, FXAA off in both) within stated thresholds, in 8-bit levels of
  the largest channel difference: Phong mean <= 0.1 and 99th percentile <= 1
  (measured 0.010 and 0); Gouraud mean <= 2 and p99 <= 30 (1.33, 15);
- the image is the same for every rank count: it must equal the baseline
  Testing/Data/Baseline/TestSortLastRenderView.png (made at np=1) exactly;
- FrameStatistics: one entry per rank, triangles summing to the scene's;
- no IceT class in the view's path;
- no deadlock or error with empty ranks, a 1x1 view, resizes, parallel
  projection, gradient background, hidden and scalar-coloured representations,
  text and orientation axes, interactive renders.
"""
import json
import os
import sys

from paraview.simple import *
from paraview import servermanager as sm
import sortlast_testing as slt

client_server = "SORTLAST_SERVER_PORT" in os.environ
if client_server:
    Connect("localhost", int(os.environ["SORTLAST_SERVER_PORT"]))
slt.load_plugin(globals())
if client_server:
    ranks = sm.ActiveConnection.GetNumberOfDataPartitions()
else:
    ranks = slt.rank_info()[1]
tag = "cs%d" % ranks if client_server else "np%d" % ranks
W, H = 400, 300


def camera(view):
    view.CameraPosition = [60.0, 40.0, 90.0]
    view.CameraFocalPoint = [14.0, 14.0, 14.0]
    view.CameraViewUp = [0.0, 1.0, 0.0]
    view.CameraViewAngle = 30.0
    view.CameraParallelProjection = 0


def setup(view):
    view.ViewSize = [W, H]
    view.OrientationAxesVisibility = 0
    view.Background = [0.1, 0.1, 0.15]
    view.UseColorPaletteForBackground = 0
    camera(view)


def stats(view):
    view.UpdatePropertyInformation()
    return json.loads(view.GetProperty("FrameStatistics").GetData())


scene = SortLastDemoScene(NumberOfAtoms=400, Seed=5)
spheres = Glyph(Input=scene, GlyphType="Sphere", ScaleArray=["POINTS", "radius"],
                ScaleFactor=2.0, GlyphMode="All Points")
spheres.GlyphType.ThetaResolution = 12
spheres.GlyphType.PhiResolution = 8
spheres.UpdatePipeline()
triangles = spheres.GetDataInformation().GetNumberOfCells()

stock = CreateView("RenderView")
setup(stock)
stock.UseFXAA = 0  # the SortLast view has none; compare like with like
Show(spheres, stock)
Render(stock)  # paraview.simple resets the camera on a view's first render
camera(stock)
Render(stock)
stock_png = slt.temp_path("SortLastView_stock_%s.png" % tag)
SaveScreenshot(stock_png, stock, ImageResolution=[W, H])

view = CreateView("SortLastRenderView")
setup(view)
disp = Show(spheres, view)
Render(view)
camera(view)
results = {}
for shading in ("Phong", "Gouraud", "Flat"):
    view.Shading = shading
    Render(view)
    png = slt.temp_path("SortLastView_%s_%s.png" % (shading, tag))
    SaveScreenshot(png, view, ImageResolution=[W, H])
    results[shading] = slt.image_difference(slt.read_png(png), slt.read_png(stock_png))
    print("difference to stock RenderView, %s: mean %.3f p99 %.1f max %.0f" %
          ((shading,) + results[shading]))
mean, p99, mx = results["Phong"]
slt.check(mean <= 0.1 and p99 <= 1, "Phong differs from the stock view: %s" % (results["Phong"],))
slt.check(results["Gouraud"][0] <= 2.0 and results["Gouraud"][1] <= 30,
          "Gouraud differs from the stock view: %s" % (results["Gouraud"],))

# Identical for every rank count, every algorithm, full or sparse.
view.Shading = "Phong"
baseline = slt.baseline_path("TestSortLastRenderView.png")
for algorithm in ("Pairwise Tree", "Binary Swap", "Dynamic Pairing"):
    for sparse in (1, 0):
        view.CompositingAlgorithm = algorithm
        view.SparseCompositing = sparse
        Render(view)
        png = slt.temp_path("SortLastView_%s_%d_%s.png" % (algorithm.replace(" ", ""), sparse, tag))
        SaveScreenshot(png, view, ImageResolution=[W, H])
        if not os.path.exists(baseline):
            slt.fail("no baseline %s; candidate written to %s" % (baseline, png))
        d = slt.image_difference(slt.read_png(png), slt.read_png(baseline))
        slt.check(d[2] == 0, "%s sparse=%d at %s differs from the baseline: %s" %
                  (algorithm, sparse, tag, d))
        st = stats(view)
        slt.check(st["ranks"] == ranks, "FrameStatistics ranks %s != %d" % (st["ranks"], ranks))
        for key in ("triangles", "raster_ms", "composite_ms", "bytes_sent", "bytes_received",
                    "messages", "hidden_triangles", "reversed"):
            slt.check(len(st[key]) == ranks, "FrameStatistics %s has %d entries" %
                      (key, len(st[key])))
        slt.check(all(0 <= h <= t for h, t in zip(st["hidden_triangles"], st["triangles"])),
                  "hidden triangles %s not within 0..triangles %s" %
                  (st["hidden_triangles"], st["triangles"]))
        # pvbatch: no rank presents an offscreen window (their images are read back)
        slt.check(st["presented"] == [0] * ranks, "presented %s" % st["presented"])
        slt.check(st.get("push_method") in ("upload", "shader"),
                  "push_method %r: the composite was not drawn" % st.get("push_method"))
        # the view's window has no stencil (StencilCapable 0): 32-bit depth,
        # which the upload writes without a per-pixel conversion in OpenGL
        slt.check(st["push_method"] != "upload" or st.get("push_depth") == "d32",
                  "push_depth %r, expected d32 (StencilCapable %s)" %
                  (st.get("push_depth"), view.StencilCapable))
        slt.check(sum(st["triangles"]) == triangles, "ranks rasterized %d triangles of %d" %
                  (sum(st["triangles"]), triangles))
        slt.check(st["sparse"] == bool(sparse), "FrameStatistics sparse flag")
        if ranks > 1:
            slt.check(sum(st["bytes_sent"]) > 0, "no bytes sent between %d ranks" % ranks)
print("FrameStatistics:", json.dumps(stats(view)))

# Load balancing: every rank rasterizes floor/ceil(T/P) triangles, same image.
view.CompositingAlgorithm = "Pairwise Tree"
view.SparseCompositing = 1
view.LoadBalancing = 1
Render(view)
png = slt.temp_path("SortLastView_balanced_%s.png" % tag)
SaveScreenshot(png, view, ImageResolution=[W, H])
st = stats(view)
print("balanced: before", st["triangles_before"], "after", st["triangles"])
slt.check(sum(st["triangles"]) == triangles and sum(st["triangles_before"]) == triangles,
          "balancing lost triangles: %s -> %s" % (st["triangles_before"], st["triangles"]))
slt.check(max(st["triangles"]) - min(st["triangles"]) <= 1, "unbalanced: %s" % st["triangles"])
# Moved triangles carry vertex colours instead of the colour texture
# coordinate, so Phong may differ from the baseline by a level here and there.
d = slt.image_difference(slt.read_png(png), slt.read_png(baseline))
slt.check(d[0] <= 1.0, "balanced image differs from the baseline: %s" % (d,))
view.LoadBalancing = 0

# The synchronizer the ranks that rendered used (in client-server mode the
# server's, reported through FrameStatistics).
syncname = stats(view)["synchronizer"]
print("parallel synchronizer:", syncname)
slt.check("IceT" not in syncname, "IceT in the SortLast view's path: %s" % syncname)
slt.check(syncname == ("none" if ranks == 1 else "vtkSynchronizedRenderers"),
          "unexpected synchronizer %s" % syncname)

# Edge cases: each must render without error or deadlock.
lonely = SortLastDemoScene(NumberOfAtoms=1, Seed=2)  # one atom: every other rank is empty
lonely_glyph = Glyph(Input=lonely, GlyphType="Sphere", ScaleArray=["POINTS", "radius"],
                     ScaleFactor=2.0, GlyphMode="All Points")
Hide(spheres, view)
Show(lonely_glyph, view)
view.ResetCamera()
Render(view)
st = stats(view)
slt.check(sum(1 for t in st["triangles"] if t > 0) == 1, "one atom on more than one rank: %s" %
          st["triangles"])
view.LoadBalancing = 1  # all triangles on one rank: balancing spreads them
Render(view)
st = stats(view)
slt.check(max(st["triangles"]) - min(st["triangles"]) <= 1, "not spread: %s" % st["triangles"])
view.LoadBalancing = 0
Hide(lonely_glyph, view)
Render(view)  # nothing visible anywhere
slt.check(sum(stats(view)["triangles"]) == 0, "hidden geometry was rasterized")

# RGBA colours shown directly make ParaView ask for ordered compositing; the
# view must not redistribute (and so lose or move) the data for it.
rgba = MolecularSpheres(Input=SortLastDemoScene(NumberOfAtoms=120, Seed=9))
rgba.Level = 1
rgba_disp = Show(rgba, view)
ColorBy(rgba_disp, ("POINTS", "Colors"))
rgba_disp.MapScalars = 0
view.ResetCamera()
Render(view)
rgba_triangles = rgba.GetDataInformation().GetNumberOfCells()
st = stats(view)
slt.check(sum(st["triangles"]) == rgba_triangles, "RGBA spheres: rasterized %d of %d triangles"
          % (sum(st["triangles"]), rgba_triangles))
# Translucent geometry is not drawn (documented): skipped and counted.
rgba_disp.Opacity = 0.5
Render(view)
st = stats(view)
slt.check(sum(st["triangles"]) == 0 and sum(st["skipped_props"]) >= 1,
          "translucent props: triangles %s skipped %s" % (st["triangles"], st["skipped_props"]))
Hide(rgba, view)

Show(spheres, view)
camera(view)
for size in ([1, 1], [2, 3], [317, 211], [W, H]):  # includes resizes mid-session
    view.ViewSize = size
    Render(view)
    st = stats(view)
    slt.check(st["width"] == size[0] and st["height"] == size[1],
              "frame size %dx%d for a %s view" % (st["width"], st["height"], size))

view.CameraParallelProjection = 1
view.ResetCamera()
Render(view)
view.CameraParallelProjection = 0
camera(view)

view.BackgroundColorMode = "Gradient"
view.Background2 = [0.9, 0.9, 1.0]
view.OrientationAxesVisibility = 1
text = Text(Text="SortLast")
Show(text, view)
ColorBy(disp, ("POINTS", "atom_type"))
disp.RescaleTransferFunctionToDataRange(True)
disp.SetScalarBarVisibility(view, True)
Render(view)
png = slt.temp_path("SortLastView_decorated_%s.png" % tag)
SaveScreenshot(png, view, ImageResolution=[W, H])
img = slt.read_png(png)
top, bottom = img[2, W // 2, :3].astype(int), img[H - 3, W // 2, :3].astype(int)
slt.check(abs(top - bottom).max() > 100, "no gradient background: top %s bottom %s" % (top, bottom))
colours = len(set(map(tuple, img[H // 4: 3 * H // 4, W // 4: 3 * W // 4, :3].reshape(-1, 3)[::7])))
slt.check(colours > 50, "scalar-coloured scene looks flat: %d colours" % colours)

# Interactive renders: with more than one rank ParaView shrinks the viewport
# by InteractiveRenderImageReductionFactor and scales the image back up.
factor = view.ImageReductionFactor  # the interactive one
view.InteractiveRender()
st = stats(view)
print("interactive frame: %dx%d (reduction factor %d)" % (st["width"], st["height"], factor))
if ranks > 1:
    slt.check(st["width"] == W // factor and st["height"] == H // factor,
              "interactive frame %dx%d, expected %dx%d" % (st["width"], st["height"],
                                                          W // factor, H // factor))
Render(view)
slt.check(stats(view)["width"] == W, "still render after an interactive one is not full size")
still_triangles = sum(stats(view)["triangles"])

# LOD: with the threshold at 0 MB every interactive render draws ParaView's
# decimated LOD geometry (vtkPVLODActor picks the mapper), still renders the
# full geometry again.
view.LODThreshold = 0.0
view.LODResolution = 0.2
view.InteractiveRender()
lod_triangles = sum(stats(view)["triangles"])
slt.check(0 < lod_triangles < 0.9 * still_triangles,
          "LOD interactive frame drew %d triangles, still %d" % (lod_triangles, still_triangles))
Render(view)
slt.check(sum(stats(view)["triangles"]) == still_triangles, "still render after LOD is not full")

Delete(view)
print("TestSortLastRenderView %s OK" % tag)
