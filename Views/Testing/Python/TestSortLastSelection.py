"""Hardware selection (Select Cells/Points On) in SortLastRenderView on one
rank selects exactly what the stock RenderView selects for the same scene,
camera and rectangles (the reference), and nothing crashes or hangs."""
from paraview.simple import *
import sortlast_testing as slt

slt.load_plugin(globals())
rank, ranks = slt.rank_info()
src = MolecularSpheres(Input=SortLastDemoScene(NumberOfAtoms=300), Level=2)
RECTS = ([0, 0, 299, 299], [40, 100, 140, 200], [160, 60, 280, 250])


def selected(kind, select):
    view = CreateView(kind)
    view.ViewSize = [300, 300]
    view.OrientationAxesVisibility = 0
    Show(src, view)
    ResetCamera(view)
    Render(view)
    SetActiveView(view)
    SetActiveSource(src)
    counts = []
    for rect in RECTS:
        select(Rectangle=rect, View=view)
        ex = ExtractSelection(Input=src)
        ex.UpdatePipeline()
        info = ex.GetDataInformation()
        counts.append((info.GetNumberOfCells(), info.GetNumberOfPoints()))
        Delete(ex)
        ClearSelection(src)
    Delete(view)
    return counts


for name, select in (("cells", SelectSurfaceCells), ("points", SelectSurfacePoints)):
    stock = selected("RenderView", select)
    ours = selected("SortLastRenderView", select)
    print(name, "stock", stock, "SortLast", ours)
    slt.check(all(c[0] > 0 for c in stock), "stock view selected nothing: %s" % (stock,))
    slt.check(ours == stock, "%s: SortLast selection %s differs from the stock view's %s" %
              (name, ours, stock))
print("TestSortLastSelection OK")
