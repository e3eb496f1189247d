"""Hardware selection (Select Cells/Points On) in SortLastRenderView selects
exactly what the stock RenderView (IceT) selects for the same scene, camera
and rectangles (the reference): the same ids, attributed to the same ranks.

Points on several ranks: VTK draws a point selection's ID passes without
depth, and the stock view in ParaView 5.11 then keeps only one rank's points
(measured at np 2: rank 1's, none in the left part). SortLast gives each
rank's ID pixels the depth of its own rasterized surface, so the nearest
rank wins as in one z-buffer (measured, whole / left / middle / right:
np 1 5381 / 1784 / 1911 / 1802 points, np 2 5371 / 1784 / 1974 / 1730).
There is no exact reference for that, so it is checked to select points on
every rank with at least 200 cells selected in the rectangle, none without a
rank, and at least as many points as the stock view.
"""
import os

from paraview.simple import *
from paraview import servermanager as sm
import sortlast_testing as slt

# Client-server (pvserver + this pvpython client): the selection lives on the
# server, so only the extracted counts are compared (ids per rank: pvbatch);
# there the stock view's point selection is usable as the reference.
client_server = "SORTLAST_SERVER_PORT" in os.environ
if client_server:
    Connect("localhost", int(os.environ["SORTLAST_SERVER_PORT"]))
slt.load_plugin(globals())
if client_server:
    rank, ranks = None, sm.ActiveConnection.GetNumberOfDataPartitions()
else:
    rank, ranks = slt.rank_info()
src = MolecularSpheres(Input=SortLastDemoScene(NumberOfAtoms=300), Level=2)
# whole view, left part, middle (where the slabs overlap at 2 ranks), right part
RECTS = ([0, 0, 299, 299], [0, 0, 119, 299], [120, 0, 180, 299], [181, 0, 299, 299])


def by_rank(view):
    """{process id: sorted ids} of the view's last selection (rank 0 only)."""
    sel = view.GetClientSideObject().GetLastSelection()
    out = {}
    if sel is None:
        return out
    for k in range(sel.GetNumberOfNodes()):
        node = sel.GetNode(k)
        props = node.GetProperties()
        pid = props.Get(node.PROCESS_ID()) if props.Has(node.PROCESS_ID()) else -1
        ids = node.GetSelectionList()
        vals = [int(ids.GetTuple1(i)) for i in range(ids.GetNumberOfTuples())] if ids else []
        out.setdefault(pid, set()).update(vals)
    return {p: sorted(v) for p, v in out.items()}


def selected(kind, select):
    view = CreateView(kind)
    view.ViewSize = [300, 300]
    view.OrientationAxesVisibility = 0
    Show(src, view)
    ResetCamera(view)
    Render(view)
    SetActiveView(view)
    SetActiveSource(src)
    result = []
    for rect in RECTS:
        select(Rectangle=rect, View=view)
        ids = by_rank(view) if rank == 0 else None  # None on the client
        ex = ExtractSelection(Input=src)
        ex.UpdatePipeline()
        info = ex.GetDataInformation()
        result.append((ids, info.GetNumberOfCells(), info.GetNumberOfPoints()))
        Delete(ex)
        ClearSelection(src)
    Delete(view)
    return result


def summary(res):
    return [({p: len(v) for p, v in (ids or {}).items()}, c, n) for ids, c, n in res]


for name, select in (("cells", SelectSurfaceCells), ("points", SelectSurfacePoints)):
    stock = selected("RenderView", select)
    ours = selected("SortLastRenderView", select)
    print(name, "stock", summary(stock))
    print(name, "SortLast", summary(ours))
    slt.check(stock[0][1] > 0, "%s: the stock view selected nothing" % name)
    if ranks > 1 and rank == 0 and name == "cells":  # pvbatch root
        slt.check(len(stock[0][0]) == ranks, "cells: the reference is not spread over the "
                  "ranks: %s" % (summary(stock),))
    for i, (rect, s_, o) in enumerate(zip(RECTS, stock, ours)):
        if client_server:
            if name == "cells":
                slt.check(s_[1:] == o[1:], "cells, rectangle %s: SortLast extracts %s cells/points, "
                          "the stock view %s" % (rect, o[1:], s_[1:]))
            else:
                # here the stock view keeps every rank's points (measured at
                # np 2: within 0.4% of one rank's); SortLast within 5%
                # (measured 0-4%, ids move between the middle and right parts)
                slt.check(abs(o[1] - s_[1]) <= 0.05 * s_[1] and o[1] > 0,
                          "points, rectangle %s: SortLast %s, stock %s (5%% allowed)" %
                          (rect, o[1:], s_[1:]))
        elif name == "cells" or ranks == 1:
            # ids per rank (rank 0 holds them) and the extracted counts (all ranks)
            slt.check(s_ == o, "%s, rectangle %s: SortLast selection %s differs from the "
                      "stock view's %s" % (name, rect, summary([o]), summary([s_])))
        elif rank == 0:
            cell_ranks = set(p for p, v in cells[i][0].items() if len(v) >= 200)
            slt.check(-1 not in o[0], "points, rectangle %s: SortLast %s has points with no "
                      "rank" % (rect, summary([o])))
            slt.check(cell_ranks <= set(o[0].keys()) and o[1] >= s_[1],
                      "points, rectangle %s: SortLast %s should have points on ranks %s "
                      "(those with >= 200 of its cells) and no fewer than the stock view's %s" %
                      (rect, summary([o]), sorted(cell_ranks), summary([s_])))
    if name == "cells":
        cells = ours
print("TestSortLastSelection OK")
