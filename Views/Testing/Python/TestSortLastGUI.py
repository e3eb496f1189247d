"""GUI smoke test, run by the Qt client: paraview --script=THIS --exit, built-in
or connected to a pvserver (--server-url; the statistics then come from the
server's ranks).

Loads the plugin, creates the SortLast view, renders the demo scene, saves a
screenshot and checks it. Writes $SORTLAST_GUI_MARKER only when every check
passed (the client's exit code does not report script errors).
"""
import os
from paraview.simple import *
import sortlast_testing as slt

slt.load_plugin(globals())
view = CreateView("SortLastRenderView")
AssignViewToLayout(view)
view.ViewSize = [320, 240]
view.OrientationAxesVisibility = 1
scene = Glyph(Input=SortLastDemoScene(NumberOfAtoms=300), GlyphType="Sphere",
              ScaleArray=["POINTS", "radius"], ScaleFactor=2.0, GlyphMode="All Points")
Show(scene, view)
ResetCamera(view)
Render(view)
png = slt.temp_path("SortLastGUI.png")
SaveScreenshot(png, view, ImageResolution=[320, 240])
img = slt.read_png(png)
view.UpdatePropertyInformation()
import json
stats = json.loads(view.GetProperty("FrameStatistics").GetData())
# Built-in, the GUI's own window presents its frames; a server's offscreen
# ranks do not (their image is read back and sent here).
remote = servermanager.ActiveConnection.IsRemote()
presented_ok = stats["presented"] == ([0] * stats["ranks"] if remote else [1])
ok = (img.shape[0] == 240 and img.shape[1] == 320 and img[..., :3].max() > 100
      and sum(stats["triangles"]) == scene.GetDataInformation().GetNumberOfCells()
      and presented_ok)
print("GUI smoke test:", "OK" if ok else "FAILED", stats)
if ok:
    with open(os.environ["SORTLAST_GUI_MARKER"], "w") as f:
        f.write(json.dumps(stats))
