"""MarchingCubesIsosurface in pvbatch at any -np: the union of the ranks'
pieces is the serial surface, checked against independent references.

Input: a ProgrammableSource that computes an analytic field (two overlapping
balls plus ripples, closed level set 0 inside the box) on exactly the extent
it is asked for, so every rank gets its own block. On rank 0, after
servermanager.Fetch gathered all pieces:
- merged by coordinates (seam points exist once per piece, bitwise equal),
  the surface is closed and consistently oriented: every directed edge once
  and its reverse once; no triangle twice (no duplicate at seams);
- the number of distinct points equals the number of grid edges crossing the
  level set, counted brute force with numpy on the whole field;
- normals of a seam point agree between the pieces that hold it;
- area within 1% of ParaView's own Contour filter on the same input (whose
  triangle count is printed too: it duplicates triangles at seams);
- every scalar type (13 arrays, same integer values) gives the surface of the
  double array (same triangle count and area);
- STDThread backend (2 threads, on rank 0: the only rank that runs Python in
  pvbatch) gives exactly the Sequential result;
- origin 1e7, spacing 1e-2: a sphere keeps its surface (vertex distance to
  the true sphere within 5% of the spacing, area within 2%); Contour's is shown;
- non-image input: a clear error naming the type, empty output.
"""
import builtins
import math
import os
import numpy as np
from paraview.simple import *
from paraview import servermanager as sm
from vtkmodules.util.numpy_support import vtk_to_numpy
import sortlast_testing as slt

slt.load_plugin(globals())
rank, nranks = slt.rank_info()

N = 41
ORIGIN = (-1.1, -1.05, -1.0)
H = 2.2 / (N - 1)
TYPES = ["char", "signed_char", "unsigned_char", "short", "unsigned_short", "int", "unsigned_int",
         "long", "unsigned_long", "long_long", "unsigned_long_long", "float", "double"]


def field(x, y, z):
    a = 0.55 - np.sqrt((x - 0.3) ** 2 + y ** 2 + z ** 2)
    b = 0.5 - np.sqrt((x + 0.35) ** 2 + (y - 0.1) ** 2 + z ** 2)
    return np.maximum(a, b) + 0.03 * np.sin(9 * x) * np.cos(7 * y)


def make_source(n, origin, h, extra_types):
    info_script = "from paraview import util\nutil.SetOutputWholeExtent(self, [0, %d, 0, %d, 0, %d])\n" % (
        n - 1, n - 1, n - 1)
    script = """
import numpy as np
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as sddp
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkDataArray
out = self.GetOutput()
ext = self.GetOutputInformation(0).Get(sddp.UPDATE_EXTENT())
out.SetExtent(ext)
origin = %r
h = %r
out.SetOrigin(origin)
out.SetSpacing(h, h, h)
i = np.arange(ext[0], ext[1] + 1)
j = np.arange(ext[2], ext[3] + 1)
k = np.arange(ext[4], ext[5] + 1)
z, y, x = np.meshgrid(origin[2] + k * h, origin[1] + j * h, origin[0] + i * h, indexing='ij')
%s
f = field(x, y, z).ravel()
a = numpy_to_vtk(f, deep=1)
a.SetName('f')
out.GetPointData().SetScalars(a)
g = numpy_to_vtk((x + 2 * y).ravel(), deep=1)
g.SetName('g')
out.GetPointData().AddArray(g)
if %r:
    q = np.clip(np.round(60 + 55 * np.tanh(3 * f)), 0, 120)
    for t in %r:
        arr = vtkDataArray.CreateDataArray(getattr(__import__('vtkmodules.vtkCommonCore', fromlist=['x']), 'VTK_' + t.upper()))
        arr.SetName('t_' + t)
        arr.SetNumberOfTuples(q.size)
        vtk_to_numpy(arr)[:] = q
        out.GetPointData().AddArray(arr)
""" % (tuple(origin), h, FIELD_SRC, extra_types, TYPES)
    return ProgrammableSource(OutputDataSetType="vtkImageData", Script=script,
                              ScriptRequestInformation=info_script)


import inspect
FIELD_SRC = inspect.getsource(field)


def fetch_mesh(proxy):
    d = sm.Fetch(proxy)
    if d.GetNumberOfCells() == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), None, d
    p = vtk_to_numpy(d.GetPoints().GetData()).astype(np.float64)
    polys = d.GetPolys()
    conn = vtk_to_numpy(polys.GetConnectivityArray()).astype(np.int64)
    off = vtk_to_numpy(polys.GetOffsetsArray())
    slt.check(np.all(np.diff(off) == 3), "not only triangles")
    nrm = d.GetPointData().GetNormals()
    return p, conn.reshape(-1, 3), (vtk_to_numpy(nrm) if nrm is not None else None), d


def tri_area(p, t):
    if len(t) == 0:
        return 0.0
    return 0.5 * np.linalg.norm(np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]), axis=1).sum()


def unique_triangles(p, t):
    """Triangles gathered from ranks, each geometric triangle once (Contour's
    pieces overlap: each rank may hold the whole image)."""
    if len(t) == 0:
        return p, t
    _, inv = np.unique(p, axis=0, return_inverse=True)
    ids = np.sort(inv.reshape(-1)[t], axis=1)
    _, first = np.unique(ids, axis=0, return_index=True)
    return p, t[np.sort(first)]


def merged(p, t):
    u, inv = np.unique(p, axis=0, return_inverse=True)
    return u, inv.reshape(-1)[t], inv.reshape(-1)


def check_closed(u, t, what):
    slt.check(len(t) > 0, "%s: no triangles" % what)
    slt.check(np.all((t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])),
              "%s: degenerate triangle after merging seams" % what)
    st = np.sort(t, axis=1)
    nu = len(np.unique(st, axis=0))
    slt.check(nu == len(t), "%s: %d duplicated triangles" % (what, len(t) - nu))
    V = len(u)
    d = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    key = d[:, 0] * V + d[:, 1]
    ukey, cnt = np.unique(key, return_counts=True)
    slt.check(np.all(cnt == 1), "%s: a directed edge twice" % what)
    rev = d[:, 1] * V + d[:, 0]
    slt.check(np.all(np.isin(rev, ukey)), "%s: %d boundary edges (cracks)" % (
        what, int((~np.isin(rev, ukey)).sum())))


src = make_source(N, ORIGIN, H, True)
iso = MarchingCubesIsosurface(Input=src, ContourValues=[0.0], ComputeNormals=1, ComputeScalars=1,
                              InterpolateAttributes=1)
iso.UpdatePipeline()
p, t, nrm, data = fetch_mesh(iso)
ref = Contour(Input=src, ContourBy=["POINTS", "f"], Isosurfaces=[0.0])
rp, rt, _, _ = fetch_mesh(ref)
rp, rt = unique_triangles(rp, rt)

if rank == 0:
    u, mt, inv = merged(p, t)
    check_closed(u, mt, "np%d" % nranks)
    # Brute-force crossed edges of the whole field.
    i = np.arange(N)
    z, y, x = np.meshgrid(ORIGIN[2] + i * H, ORIGIN[1] + i * H, ORIGIN[0] + i * H, indexing="ij")
    f = field(x, y, z)
    inside = f >= 0.0
    crossed = builtins.sum(int((inside[tuple(slice(0, -1) if a == d else slice(None) for a in range(3))] !=
                       inside[tuple(slice(1, None) if a == d else slice(None) for a in range(3))]).sum())
                  for d in range(3))
    slt.check(len(u) == crossed, "distinct points %d, crossed edges %d" % (len(u), crossed))
    # Seam normals agree.
    slt.check(nrm is not None, "no normals")
    first = np.full(len(u), -1)
    first[inv[::-1]] = np.arange(len(inv))[::-1]
    dn = np.abs(nrm - nrm[first[inv]]).max()
    slt.check(dn < 1e-6, "normals differ across seams by %g" % dn)
    slt.check(np.abs(np.linalg.norm(nrm, axis=1) - 1).max() < 1e-5, "normals not unit")
    # Scalars: the iso value; attributes: g = x + 2y interpolated (linear, so exact).
    fs = vtk_to_numpy(data.GetPointData().GetArray("f"))
    slt.check(np.all(fs == 0.0), "ComputeScalars")
    gs = vtk_to_numpy(data.GetPointData().GetArray("g"))
    slt.check(np.abs(gs - (p[:, 0] + 2 * p[:, 1])).max() < 1e-5, "InterpolateAttributes")  # float points
    a, ra = tri_area(p, t), tri_area(rp, rt)
    print("np%d: %d triangles (Contour %d), area %.6f (Contour %.6f, ratio %.5f), %d points" % (
        nranks, len(t), len(rt), a, ra, a / ra, len(u)))
    slt.check(abs(a / ra - 1) < 0.01, "area %g vs Contour %g" % (a, ra))
    slt.check(0.9 < len(t) / len(rt) < 1.2, "triangle count %d vs Contour %d" % (len(t), len(rt)))
    # Normals face the same way as the triangles (toward decreasing f).
    fn = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    agree = np.mean(np.einsum("ij,ij->i", fn, nrm[t[:, 0]]) > 0)
    slt.check(agree > 0.99, "normals agree with winding for %.3f" % agree)

# Every scalar type gives the double array's surface.
base_n, base_a = len(t), tri_area(p, t)
for ty in TYPES:
    iso.ContourBy = ["POINTS", "t_" + ty]
    iso.ContourValues = [60.5]
    iso.UpdatePipeline()
    tp, tt, _, _ = fetch_mesh(iso)
    if ty == "double":
        dbl = (len(tt), tri_area(tp, tt))
    if rank == 0:
        if ty == "char":
            first_type = (len(tt), tri_area(tp, tt))
        slt.check(len(tt) > 0, "type %s: empty" % ty)
        slt.check(len(tt) == first_type[0] and abs(tri_area(tp, tt) - first_type[1]) < 1e-9 * first_type[1],
                  "type %s: %d triangles vs %d" % (ty, len(tt), first_type[0]))
if rank == 0:
    slt.check(dbl[0] == first_type[0], "double vs char")

# STDThread with 2 threads = Sequential, bit for bit.
from vtkmodules.vtkCommonCore import vtkSMPTools
iso.ContourBy = ["POINTS", "f"]
iso.ContourValues = [0.0, 0.1]
iso.UpdatePipeline()
sp, st, sn, _ = fetch_mesh(iso)
backend = vtkSMPTools.GetBackend()
vtkSMPTools.SetBackend("STDThread")
vtkSMPTools.Initialize(2)
iso.ComputeScalars = 0
iso.UpdatePipeline()
iso.ComputeScalars = 1
iso.UpdatePipeline()
tp2, tt2, tn2, _ = fetch_mesh(iso)
got = vtkSMPTools.GetBackend()
vtkSMPTools.SetBackend(backend)
if rank == 0:
    slt.check(got == "STDThread", "backend %s" % got)
    slt.check(np.array_equal(sp, tp2) and np.array_equal(st, tt2) and np.array_equal(sn, tn2),
              "STDThread result differs from Sequential")

# Origin 1e7, spacing 1e-2: a sphere of radius 0.2 keeps its surface.
far = (1e7, 1e7, 1e7)
sph = ProgrammableSource(OutputDataSetType="vtkImageData",
                         ScriptRequestInformation="from paraview import util\nutil.SetOutputWholeExtent(self, [0, 50, 0, 50, 0, 50])\n",
                         Script="""
import numpy as np
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as sddp
from vtkmodules.util.numpy_support import numpy_to_vtk
out = self.GetOutput()
ext = self.GetOutputInformation(0).Get(sddp.UPDATE_EXTENT())
out.SetExtent(ext)
out.SetOrigin(1e7, 1e7, 1e7)
out.SetSpacing(0.01, 0.01, 0.01)
i = np.arange(ext[0], ext[1] + 1); j = np.arange(ext[2], ext[3] + 1); k = np.arange(ext[4], ext[5] + 1)
z, y, x = np.meshgrid((k - 25) * 0.01, (j - 25) * 0.01, (i - 25) * 0.01, indexing='ij')
a = numpy_to_vtk((np.sqrt(x * x + y * y + z * z)).ravel(), deep=1)
a.SetName('r')
out.GetPointData().SetScalars(a)
""")
fiso = MarchingCubesIsosurface(Input=sph, ContourValues=[0.2], ComputeNormals=0)
fiso.UpdatePipeline()
# Fetch hands over float points: shift by -1e7 on the ranks first (in double:
# the Transform filter keeps the precision of its input).
def shifted(proxy):
    tr = Transform(Input=proxy)
    tr.Transform.Translate = [-1e7, -1e7, -1e7]
    return fetch_mesh(tr)


fp, ft, _, _ = shifted(fiso)
fc = Contour(Input=sph, ContourBy=["POINTS", "r"], Isosurfaces=[0.2])
cp, ct, _, _ = shifted(fc)
cp, ct = unique_triangles(cp, ct)
if rank == 0:
    # (float points there would be off by up to 0.5, i.e. 50 spacings)
    c = 0.25
    err = np.abs(np.linalg.norm(fp - c, axis=1) - 0.2).max()
    fa = tri_area(fp, ft)
    u, mt, _ = merged(fp, ft)
    check_closed(u, mt, "origin 1e7")
    ca = tri_area(cp, ct)
    print("origin 1e7: %d triangles, max |r - R| = %.3g spacing, area ratio %.5f; Contour: %d triangles, "
          "area ratio %.5f" % (len(ft), err / 0.01, fa / (4 * math.pi * 0.04), len(ct), ca / (4 * math.pi * 0.04)))
    slt.check(err < 0.05 * 0.01, "vertex error %g at origin 1e7" % err)
    slt.check(abs(fa / (4 * math.pi * 0.04) - 1) < 0.02, "area %g at origin 1e7" % fa)

# Non-image input: a clear error, empty output.
from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow
win = vtkStringOutputWindow()
old = vtkOutputWindow.GetInstance()
vtkOutputWindow.SetInstance(win)
bad = MarchingCubesIsosurface(Input=Sphere(), ContourValues=[0.0])
bad.UpdatePipeline()
vtkOutputWindow.SetInstance(old)
msg = win.GetOutput()
slt.check(bad.GetDataInformation().GetNumberOfCells() == 0, "non-image input produced cells")
slt.check("needs vtkImageData input" in msg and "vtkPolyData" in msg, "no clear error: %r" % msg[:300])
print("TestMarchingCubesIsosurface np%d OK" % nranks)
