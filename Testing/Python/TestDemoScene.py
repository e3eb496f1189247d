"""The plugin loads and its demo scene source splits atoms across ranks.

pvbatch at any -np, or pvpython connected to pvserver ($SORTLAST_SERVER_PORT):
the union of the ranks' pieces is the whole scene (every atom exactly once),
and the stock view renders it.
"""
import os
from paraview.simple import *
from paraview import servermanager as sm
import sortlast_testing as slt

if "SORTLAST_SERVER_PORT" in os.environ:
    Connect("localhost", int(os.environ["SORTLAST_SERVER_PORT"]))
slt.load_plugin(globals())

scene = SortLastDemoScene(NumberOfAtoms=3000, Seed=3)
scene.UpdatePipeline()
info = scene.GetDataInformation()
n = info.GetNumberOfPoints()
slt.check(n > 2900 and n <= 3000, "demo scene has %d atoms" % n)
slt.check(scene.PointData["radius"] is not None, "no radius array")
lo, hi = scene.PointData["radius"].GetRange()
slt.check(abs(lo - 1.2) < 1e-6 and abs(hi - 1.8) < 1e-6, "radius range %g..%g" % (lo, hi))

# Pieces partition the atoms: gathered on the client, no atom appears twice.
from vtkmodules.util.numpy_support import vtk_to_numpy
import numpy
gathered = sm.Fetch(scene)
pts = vtk_to_numpy(gathered.GetPoints().GetData())
slt.check(len(pts) == n, "fetched %d atoms of %d" % (len(pts), n))
slt.check(len(numpy.unique(pts, axis=0)) == n, "an atom is on two ranks")

view = CreateRenderView()
view.ViewSize = [320, 240]
Show(Glyph(Input=scene, GlyphType="Sphere", ScaleArray=["POINTS", "radius"],
           ScaleFactor=2.0, GlyphMode="All Points"), view)
ResetCamera(view)
out = slt.temp_path("DemoScene_%s.png" % ("cs" if "SORTLAST_SERVER_PORT" in os.environ else
                                          "np%d" % slt.rank_info()[1]))
SaveScreenshot(out, view)
if slt.rank_info()[0] == 0:
    img = slt.read_png(out)
    slt.check(img.shape[0] == 240 and img.shape[1] == 320, "screenshot size %s" % (img.shape,))
    slt.check(img[..., :3].max() > 100, "screenshot is blank")
print("TestDemoScene: %d atoms OK" % n)
