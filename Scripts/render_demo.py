"""The main job: render the generated default scene on every pvbatch rank.

mpirun -np N pvbatch render_demo.py --output DIR [--atoms N] [--size W H]
Writes DIR/demo.png (the composite) and prints where the images went.
"""
import argparse
import os
import sys

from paraview.simple import *
import sortlast_testing as slt

ap = argparse.ArgumentParser()
ap.add_argument("--output", required=True)
ap.add_argument("--atoms", type=int, default=2232)
ap.add_argument("--size", type=int, nargs=2, default=[1024, 1024])
args = ap.parse_args()
slt.load_plugin(globals())
rank, size = slt.rank_info()

scene = SortLastDemoScene(NumberOfAtoms=args.atoms)
spheres = Glyph(Input=scene, GlyphType="Sphere", ScaleArray=["POINTS", "radius"],
                ScaleFactor=2.0, GlyphMode="All Points")
spheres.GlyphType.ThetaResolution = 16
spheres.GlyphType.PhiResolution = 9
view = CreateRenderView()
view.ViewSize = args.size
display = Show(spheres, view)
ColorBy(display, ("POINTS", "atom_type"))
display.RescaleTransferFunctionToDataRange(True)
view.CameraPosition = [1, 0.6, 0.8]
view.CameraFocalPoint = [0, 0, 0]
ResetCamera(view)
os.makedirs(args.output, exist_ok=True)
png = os.path.join(args.output, "demo.png")
SaveScreenshot(png, view)
if rank == 0:
    tri = spheres.GetDataInformation().GetNumberOfCells()
    print("sortlast demo: %d atoms, %d triangles, %d ranks, view %s" %
          (scene.GetDataInformation().GetNumberOfPoints(), tri, size, view.GetXMLName()))
    print("sortlast demo: composite image written to %s" % png)
