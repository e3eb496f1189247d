"""Hardware selection (Select Cells/Points On) in SortLastRenderView selects
what the stock RenderView (IceT) selects for the same scene, camera and
rectangles (the reference), and nothing crashes or hangs.

One rank: every rectangle equal. Several ranks (the demo scene's atoms are
x-slabs, one per rank): rectangles over one rank's atoms only are equal (they
need the ID passes composited: rank 1's region selected nothing before); a
rectangle over several ranks' atoms loses some cells (known, documented,
warned at run time), so it is only checked to be a non-empty subset size."""
from paraview.simple import *
import sortlast_testing as slt

slt.load_plugin(globals())
rank, ranks = slt.rank_info()
src = MolecularSpheres(Input=SortLastDemoScene(NumberOfAtoms=300), Level=2)
# whole view; left (rank 0 at np 2); right (the last rank at np 2)
RECTS = ([0, 0, 299, 299], [0, 0, 119, 299], [181, 0, 299, 299])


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


# Points only on one rank: at 2 ranks the stock view itself selects no points
# in the left half (its reference is not usable there).
kinds = [("cells", SelectSurfaceCells)] + ([("points", SelectSurfacePoints)] if ranks == 1 else [])
for name, select in kinds:
    stock = selected("RenderView", select)
    ours = selected("SortLastRenderView", select)
    print(name, "stock", stock, "SortLast", ours)
    slt.check(all(c[0] > 0 for c in stock), "stock view selected nothing: %s" % (stock,))
    # rectangles that must match exactly: all on one rank, the one-rank
    # halves on two (more ranks make slabs narrower than these rectangles)
    exact = {1: [0, 1, 2], 2: [1, 2]}.get(ranks, [])
    slt.check([ours[i] for i in exact] == [stock[i] for i in exact],
              "%s: SortLast selection %s differs from the stock view's %s" % (name, ours, stock))
    slt.check(all(0 < o[0] <= s_[0] for o, s_ in zip(ours, stock)),
              "%s: SortLast selection %s empty or larger than the stock view's %s" %
              (name, ours, stock))
print("TestSortLastSelection OK")
