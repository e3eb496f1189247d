"""Run under the IceT tripwire (Views/Testing/Cxx/slIceTTripwire.c, LD_PRELOAD).

    pvbatch TestSortLastNoIceT.py sortlast   renders only SortLast views: must pass
    pvbatch TestSortLastNoIceT.py stock      renders the stock RenderView: must trip
"""
import sys
from paraview.simple import *
import sortlast_testing as slt

slt.load_plugin(globals())
mode = sys.argv[1]
view = CreateView("SortLastRenderView" if mode == "sortlast" else "RenderView")
view.ViewSize = [160, 120]
src = Glyph(Input=SortLastDemoScene(NumberOfAtoms=200), GlyphType="Sphere",
            ScaleArray=["POINTS", "radius"], ScaleFactor=2.0, GlyphMode="All Points")
Show(src, view)
for i in range(3):
    view.CameraPosition = [40 + 10 * i, 30, 60]
    Render(view)
SaveScreenshot(slt.temp_path("NoIceT_%s_np%d.png" % (mode, slt.rank_info()[1])), view)
print("rendered %s frames without IceT" % mode)
