"""The main job: render the generated default scene with SortLast on every rank.

mpirun -np N pvbatch render_demo.py --output DIR [--atoms N] [--size W H] [--level L]

The scene: SortLastDemoScene (random close-packed atoms, one x-slab per rank)
-> MolecularSpheres (icosphere level L, element colours) shown in the
SortLastRenderView (software rasterizer + SortLast z-compositor, no IceT).
Writes DIR/demo.png (the composite as ParaView saves it), DIR/ranks/rankN.png
(each rank's own image) and DIR/ranks/composite.png (the seed's Figure 4),
DIR/frame_statistics.json, and prints where they went.
"""
import argparse
import json
import os

from paraview.simple import *
import sortlast_testing as slt

ap = argparse.ArgumentParser()
ap.add_argument("--output", required=True)
ap.add_argument("--atoms", type=int, default=2232)
ap.add_argument("--size", type=int, nargs=2, default=[1024, 1024])
ap.add_argument("--level", type=int, default=2)  # 320 triangles per atom
args = ap.parse_args()
slt.load_plugin(globals())
rank, size = slt.rank_info()

out = os.path.abspath(args.output)
ranks_dir = os.path.join(out, "ranks")
os.makedirs(ranks_dir, exist_ok=True)

scene = SortLastDemoScene(NumberOfAtoms=args.atoms)
spheres = MolecularSpheres(Input=scene)
spheres.TessellationMode = "Fixed Level"
spheres.Level = args.level
spheres.ColorMode = "Element"

view = CreateView("SortLastRenderView")
view.ViewSize = args.size
view.OrientationAxesVisibility = 1
display = Show(spheres, view)
ColorBy(display, ("POINTS", "Colors"))
display.MapScalars = 0  # the element (CPK) colours as they are, no lookup table
view.CameraPosition = [1, 0.6, 0.8]
view.CameraFocalPoint = [0, 0, 0]
ResetCamera(view)
Render(view)
view.RankImageDirectory = ranks_dir
Render(view)
png = os.path.join(out, "demo.png")
SaveScreenshot(png, view)
view.RankImageDirectory = ""
view.UpdatePropertyInformation()
stats = json.loads(view.GetProperty("FrameStatistics").GetData())
if rank == 0:
    with open(os.path.join(out, "frame_statistics.json"), "w") as f:
        json.dump(stats, f, indent=1)
    print("sortlast demo: %d atoms, %d triangles on %d ranks (per rank %s), %dx%d, %s"
          % (scene.GetDataInformation().GetNumberOfPoints(), sum(stats["triangles"]), size,
             stats["triangles"], args.size[0], args.size[1], view.GetXMLName()))
    print("sortlast demo: raster ms per rank %s, composite ms per rank %s, bytes sent %s"
          % ([round(x, 1) for x in stats["raster_ms"]],
             [round(x, 1) for x in stats["composite_ms"]], stats["bytes_sent"]))
    print("sortlast demo: composite image written to %s" % png)
    print("sortlast demo: each rank's image and the composite in %s" % ranks_dir)
