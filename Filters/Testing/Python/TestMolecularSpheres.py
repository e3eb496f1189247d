"""MolecularSpheres on real molecules and the demo scene, at any -np.

pvbatch at -np 1..4. References are independent of the filter:
- triangle counts: 20*4^L per atom (+ 4*BondResolution per bond), the atoms
  and bonds counted from the readers' own output;
- bounds: the atoms' extents (centre -+ radius, numpy) minus at most the
  level's error (the mesh is inscribed);
- per-atom colours: every output colour is one of the input's rgb_colors;
- the Gaussian Cube reader's vtkMolecule: radii from vtkPeriodicTable;
- parallel = serial: the same filter on the whole scene held by rank 0 only;
- the default tolerance meshes (fewest triangles, balanced): bounds within the
  tolerance on either side of the atoms' extents;
- re-execution writing into the previous output's arrays: equal to a fresh
  filter's output, and never into an array someone else still holds;
- bad input: no radius array (element radii, same bounds as the PDB radii,
  which are the same van der Waals table), NaN / negative / zero radii and NaN
  positions (counted in numpy), empty input, a 1e7 offset (double points, the
  geometry equals the un-offset one to 1e-6).
"""
import math
import numpy
from paraview.simple import *
from paraview import servermanager as sm
from vtkmodules.util.numpy_support import vtk_to_numpy
import sortlast_testing as slt

slt.load_plugin(globals())
rank, nranks = slt.rank_info()
# Icosphere errors for radius 1 (levels 0..3), 1 - inradius/circumradius for
# level 0 and the published values above (checked exactly in the core test).
ERR = [0.2053, 0.06583, 0.01776, 0.004529]


def fetch_points(proxy):
    d = sm.Fetch(proxy)
    return d, vtk_to_numpy(d.GetPoints().GetData()).astype(numpy.float64)


def triangles(proxy):
    proxy.UpdatePipeline()
    return proxy.GetDataInformation().GetNumberOfCells()


def line_pairs(polydata):
    lines = polydata.GetLines()
    if lines is None or lines.GetNumberOfCells() == 0:
        return 0
    off = vtk_to_numpy(lines.GetOffsetsArray())
    return int(numpy.sum(numpy.maximum(off[1:] - off[:-1] - 1, 0)))


def check_bounds(out, centres, radii, err, what):
    lo = (centres - radii[:, None]).min(axis=0)
    hi = (centres + radii[:, None]).max(axis=0)
    out.UpdatePipeline()
    b = out.GetDataInformation().GetBounds()
    blo = numpy.array(b[0::2])
    bhi = numpy.array(b[1::2])
    tol = err * radii.max() + 1e-4
    slt.check(numpy.all(blo >= lo - 1e-4) and numpy.all(blo <= lo + tol),
              "%s: lower bounds %s vs atoms %s" % (what, blo, lo))
    slt.check(numpy.all(bhi <= hi + 1e-4) and numpy.all(bhi >= hi - tol),
              "%s: upper bounds %s vs atoms %s" % (what, bhi, hi))


# --- PDB files: counts, bounds, colours, bonds --------------------------------
for name in ("adk_open.pdb", "1hvr.pdb"):
    reader = PDBReader(FileName=slt.data_path(name))
    atoms, centres = fetch_points(reader)
    n = atoms.GetNumberOfPoints()
    radii = vtk_to_numpy(atoms.GetPointData().GetArray("radius"))[:, 0].astype(numpy.float64)
    slt.check(n > 1000, "%s: %d atoms" % (name, n))
    spheres = MolecularSpheres(Input=reader, Level=1)
    slt.check(triangles(spheres) == 80 * n, "%s: %d triangles for %d atoms" % (name, triangles(spheres), n))
    check_bounds(spheres, centres, radii, ERR[1], name)
    out = sm.Fetch(spheres)
    col = out.GetPointData().GetScalars()
    slt.check(col is not None and col.GetName() == "Colors" and col.GetDataType() == 3
              and col.GetNumberOfComponents() == 3, "%s: Colors not active uchar RGB" % name)
    slt.check(out.GetPointData().GetNormals().GetDataType() == 10, "%s: normals not float" % name)
    slt.check(out.GetPoints().GetDataType() == 10, "%s: points not float" % name)
    incol = {tuple(c) for c in vtk_to_numpy(atoms.GetPointData().GetArray("rgb_colors"))}
    outcol = {tuple(c) for c in numpy.unique(vtk_to_numpy(col), axis=0)}
    slt.check(outcol <= incol and len(outcol) == len(incol), "%s: colours %s vs %s" % (name, outcol, incol))
    # Only what is asked: no normals, no colours.
    bare = MolecularSpheres(Input=reader, Level=1, GenerateNormals=0, GenerateColors=0)
    bare_out = sm.Fetch(bare)
    slt.check(bare_out.GetPointData().GetNumberOfArrays() == 0, "%s: arrays not asked for" % name)
    # Bonds: 4*resolution triangles per bonded pair of the reader's lines.
    pairs = line_pairs(atoms)
    slt.check(pairs > n / 2, "%s: %d bonds" % (name, pairs))
    bonded = MolecularSpheres(Input=reader, Level=1, GenerateBonds=1, BondResolution=6)
    slt.check(triangles(bonded) == 80 * n + 24 * pairs, "%s: bonds %d" % (name, triangles(bonded)))
    # No radius array: element (van der Waals) radii, the table the reader uses too.
    noradius = PassArrays(Input=reader, PointDataArrays=["atom_type"])
    dflt = MolecularSpheres(Input=noradius, Level=1)
    slt.check(triangles(dflt) == 80 * n, "%s: no radius array gave %d" % (name, triangles(dflt)))
    check_bounds(dflt, centres, radii, ERR[1], name + " without radius array")
    # Random colours depend on the atom, not the rank: as many as atoms (almost).
    rnd = MolecularSpheres(Input=reader, Level=0, ColorMode="Random")
    rcol = numpy.unique(vtk_to_numpy(sm.Fetch(rnd).GetPointData().GetScalars()), axis=0)
    slt.check(len(rcol) > 0.99 * n, "%s: %d random colours for %d atoms" % (name, len(rcol), n))
    for p in (rnd, dflt, noradius, bonded, bare, spheres, reader):
        Delete(p)

# --- Gaussian Cube reader: a vtkMolecule ---------------------------------------
from vtkmodules.vtkDomainsChemistry import vtkPeriodicTable
table = vtkPeriodicTable()
cube = GaussianCubeReader(FileName=slt.data_path("glycine_density.cube"))
mol = sm.Fetch(OutputPort(cube, 0))
slt.check(mol.IsA("vtkMolecule") and mol.GetNumberOfAtoms() == 10, "cube: no 10-atom molecule")
mc = numpy.array([mol.GetAtomPosition(i) for i in range(10)], dtype=numpy.float64)
mr = numpy.array([table.GetVDWRadius(mol.GetAtomAtomicNumber(i)) for i in range(10)])
msph = MolecularSpheres(Input=OutputPort(cube, 0), Level=3, ColorMode="Element")
slt.check(triangles(msph) == 10 * 1280, "cube: %d triangles" % triangles(msph))
check_bounds(msph, mc, mr, ERR[3], "cube molecule")
mcov = MolecularSpheres(Input=OutputPort(cube, 0), Level=1, RadiusMode="Covalent", RadiusScale=2.0)
cr = 2.0 * numpy.array([table.GetCovalentRadius(mol.GetAtomAtomicNumber(i)) for i in range(10)])
check_bounds(mcov, mc, cr, ERR[1], "cube molecule, covalent")

# --- Demo scene: split across ranks; parallel = serial --------------------------
scene = SortLastDemoScene(NumberOfAtoms=1500, Seed=5)
whole, wc = fetch_points(scene)
na = whole.GetNumberOfPoints()
wr = vtk_to_numpy(whole.GetPointData().GetArray("radius")).astype(numpy.float64)
par = MolecularSpheres(Input=scene, Level=2)
slt.check(triangles(par) == 320 * na, "demo: %d triangles for %d atoms" % (triangles(par), na))
check_bounds(par, wc, wr, ERR[2], "demo")
# The whole scene on rank 0 only (a one-piece file: the other ranks read
# nothing): the serial answer.
from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter
whole_file = slt.temp_path("MolecularSpheres_whole_np%d.vtp" % nranks)
w = vtkXMLPolyDataWriter()
w.SetInputData(whole)
w.SetFileName(whole_file)
w.SetDataModeToAscii()
w.Write()
serial_src = XMLPolyDataReader(FileName=[whole_file])
cam = dict(TessellationMode="Screen Tolerance", PixelTolerance=0.5, CameraPosition=[0, 0, 120],
           CameraFocalPoint=[0, 0, 0], CameraViewAngle=30, ViewportHeight=800, MaxLevel=5)
for mode in (dict(TessellationMode="World Tolerance", WorldTolerance=0.02), cam,
             dict(cam, ParallelProjection=1, ParallelScale=40)):
    p = MolecularSpheres(Input=scene, **mode)
    s = MolecularSpheres(Input=serial_src, **mode)
    tp, ts = triangles(p), triangles(s)
    # At least the coarsest mesh (the 4-triangle hull) per atom.
    slt.check(tp == ts and tp >= 4 * na, "demo %s: parallel %d vs serial %d" % (mode, tp, ts))
    Delete(p)
    Delete(s)
# World tolerance: each atom's level is the smallest meeting it (radius only).
# Radii 1.2 .. 1.8: 1.2 gets level 2 (0.0213 <= 0.025), the others level 3.
wt = MolecularSpheres(Input=scene, TessellationMode="World Tolerance", WorldTolerance=0.025,
                      SphereFamily="Icosphere Levels", SpherePlacement="Inscribed")
levels = numpy.array([next(l for l in range(4) if r * ERR[l] <= 0.025 or l == 3) for r in wr])
slt.check(len(set(levels)) == 2, "demo world tolerance: levels %s" % set(levels))
slt.check(triangles(wt) == int(numpy.sum(20 * 4 ** levels)), "demo world tolerance count")
# The default tolerance meshes (fewest triangles: hulls of spread points and
# geodesic frequencies; balanced placement):
# the mesh straddles each sphere within the tolerance, so the output bounds
# are the atoms' extents within +-tolerance; far fewer triangles.
wg = MolecularSpheres(Input=scene, TessellationMode="World Tolerance", WorldTolerance=0.025)
wlo = (wc - wr[:, None]).min(axis=0)
whi = (wc + wr[:, None]).max(axis=0)
wg.UpdatePipeline()
gb = numpy.array(wg.GetDataInformation().GetBounds())
slt.check(numpy.all(numpy.abs(gb[0::2] - wlo) <= 0.025 + 1e-4) and
          numpy.all(numpy.abs(gb[1::2] - whi) <= 0.025 + 1e-4),
          "demo default (fewest, balanced) bounds %s vs atoms %s %s" % (gb, wlo, whi))
slt.check(triangles(wg) < 0.45 * triangles(wt), "demo default (fewest, balanced): %d vs icosphere inscribed %d" % (
    triangles(wg), triangles(wt)))
# Never more triangles than the geodesic frequencies alone (the front holds them).
wgeo = MolecularSpheres(Input=scene, TessellationMode="World Tolerance", WorldTolerance=0.025,
                        SphereFamily="Geodesic Frequencies")
slt.check(triangles(wg) <= triangles(wgeo), "demo fewest %d vs geodesic %d" % (triangles(wg), triangles(wgeo)))
Delete(wgeo)
Delete(wg)

# --- Re-execution (ReuseOutputMemory) --------------------------------------------
# Same atoms, new colours (Seed), the filter updated as a plain VTK algorithm
# (through the proxy, ParaView itself keeps a shallow copy of the output, so
# there the arrays are always fresh): the previous output's arrays are written
# in place only when nothing else holds them. An array held here keeps its
# content; without holders the memory is reused (LastReuse, from PrintSelf);
# the output always equals a fresh filter's.
import re


def arrays_of(alg):
    pd = alg.GetClientSideObject().GetOutput()
    pdat = pd.GetPointData()
    return [vtk_to_numpy(pd.GetPoints().GetData()).copy(), vtk_to_numpy(pdat.GetNormals()).copy(),
            vtk_to_numpy(pdat.GetScalars()).copy(), vtk_to_numpy(pd.GetPolys().GetConnectivityArray()).copy(),
            vtk_to_numpy(pd.GetPolys().GetOffsetsArray()).copy()]


def run_direct(alg, **props):
    for k, v in props.items():
        setattr(alg, k, v)
    o = alg.GetClientSideObject()
    o.Modified()
    o.Update()
    return int(re.search(r"LastReuse: (\d+)", str(o)).group(1))


rreader = PDBReader(FileName=slt.data_path("1hvr.pdb"))
reuse = MolecularSpheres(Input=rreader, Level=2, ColorMode="Random", Seed=1)
fresh = MolecularSpheres(Input=rreader, Level=2, ColorMode="Random", Seed=1, ReuseOutputMemory=0)
reuse.UpdatePipeline()
fresh.UpdatePipeline()
if reuse.GetClientSideObject().GetOutput().GetNumberOfPoints() > 0:  # rank 0 holds atoms
    run_direct(reuse)
    held = reuse.GetClientSideObject().GetOutput().GetPoints().GetData()  # a downstream holder
    held_copy = vtk_to_numpy(held).copy()
    run_direct(reuse, Seed=2)  # the other arrays may be reused, not this one
    now = reuse.GetClientSideObject().GetOutput().GetPoints().GetData()
    slt.check(now.GetVoidPointer(0) != held.GetVoidPointer(0), "reuse: a held array was reused")
    slt.check(numpy.array_equal(vtk_to_numpy(held), held_copy), "reuse: a held array was overwritten")
    del now
    del held
    steps = [(dict(Seed=3), 2), (dict(Seed=4), 2), (dict(Level=1), 0), (dict(Level=1, Seed=5), 2),
             (dict(GenerateBonds=1), 0), (dict(Seed=6), 2), (dict(TessellationMode="World Tolerance",
             WorldTolerance=0.03), 0), (dict(RadiusScale=1.0001), 2)]  # (the same levels)
    for props, expected in steps:
        got = run_direct(reuse, **props)
        run_direct(fresh, **props)
        slt.check(got == expected, "reuse %s: LastReuse %d, expected %d" % (props, got, expected))
        ra, fa = arrays_of(reuse), arrays_of(fresh)
        slt.check(len(ra[0]) > 0 and all(numpy.array_equal(x, y) for x, y in zip(ra, fa)),
                  "reuse %s: output differs from a fresh filter's" % props)
for p in (fresh, reuse, rreader):
    Delete(p)

# --- Bad input ------------------------------------------------------------------
bad = ProgrammableFilter(Input=scene)
bad.Script = """
import numpy
from vtkmodules.util.numpy_support import vtk_to_numpy
inp = self.GetInputDataObject(0, 0)
out = self.GetOutputDataObject(0)
out.DeepCopy(inp)
r = vtk_to_numpy(out.GetPointData().GetArray("radius"))
p = vtk_to_numpy(out.GetPoints().GetData())
ids = numpy.round(p[:, 0] * 1000).astype(numpy.int64)  # rank-independent atom key
r[ids % 7 == 0] = numpy.nan
r[ids % 11 == 1] = -1.0
r[ids % 13 == 2] = 0.0
p[ids % 17 == 3, 1] = numpy.nan
"""
badd = sm.Fetch(bad)
br = vtk_to_numpy(badd.GetPointData().GetArray("radius"))
bp = vtk_to_numpy(badd.GetPoints().GetData())
good = numpy.isfinite(br) & (br > 0) & numpy.all(numpy.isfinite(bp), axis=1)
slt.check(0 < good.sum() < na - 100, "bad input: %d good of %d" % (good.sum(), na))
bs = MolecularSpheres(Input=bad, Level=1)
if nranks == 1:  # the one warning, captured (the filter runs in this process)
    from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow
    previous = vtkOutputWindow.GetInstance()
    previous.Register(None)
    capture = vtkStringOutputWindow()
    vtkOutputWindow.SetInstance(capture)
    bs.UpdatePipeline()
    vtkOutputWindow.SetInstance(previous)
    text = capture.GetOutput()
    expected = "%d of %d atoms skipped" % (na - good.sum(), na)
    slt.check(text.count("atoms skipped") == 1 and expected in text,
              "bad input: warning %r, expected %r" % (text, expected))
slt.check(triangles(bs) == 80 * int(good.sum()), "bad input: %d triangles, %d good atoms"
          % (triangles(bs), good.sum()))
bsd = sm.Fetch(bs)
slt.check(numpy.all(numpy.isfinite(vtk_to_numpy(bsd.GetPoints().GetData()))), "bad input: NaN points")

empty = MolecularSpheres(Input=SortLastDemoScene(NumberOfAtoms=0), Level=3, GenerateBonds=1)
slt.check(triangles(empty) == 0, "empty input gave triangles")

# 1e7 offset: added in double; double points; same geometry as without it.
far = ProgrammableFilter(Input=scene)
far.Script = """
from vtkmodules.vtkCommonCore import vtkPoints
inp = self.GetInputDataObject(0, 0)
out = self.GetOutputDataObject(0)
out.ShallowCopy(inp)
pts = vtkPoints()
pts.SetDataTypeToDouble()
pts.DeepCopy(inp.GetPoints())
from vtkmodules.util.numpy_support import vtk_to_numpy
a = vtk_to_numpy(pts.GetData())
a += 1.0e7
pts.Modified()
out.SetPoints(pts)
"""
near_out = sm.Fetch(MolecularSpheres(Input=scene, Level=2, ColorMode="Random",
                                     OutputPointsPrecision="Double"))
far_out = sm.Fetch(MolecularSpheres(Input=far, Level=2, ColorMode="Random"))
slt.check(far_out.GetPoints().GetDataType() == 11, "1e7 offset: points are not double")
a = vtk_to_numpy(near_out.GetPoints().GetData())
b = vtk_to_numpy(far_out.GetPoints().GetData()) - 1.0e7
slt.check(a.shape == b.shape, "1e7 offset: %s vs %s" % (a.shape, b.shape))
# Pieces may come back in another order: compare sorted coordinates.
dev = numpy.abs(numpy.sort(a, axis=0) - numpy.sort(b, axis=0)).max()
slt.check(dev < 1e-6, "1e7 offset: geometry moved by %g" % dev)
# --- Rendering (last: a view left behind must not meet later collectives) ---
# The uchar "Colors" are shown as they are with MapScalars off: oxygen
# (rgb_colors 255,12,12 in the PDB reader) gives red pixels, nitrogen
# (12,12,255) blue ones, whatever the lighting does to their brightness.
# Serial only: placed before the Cube-reader section this render made np 2-4
# hang in a barrier every time; placed last, np 4 still hung once in ~6 runs
# (where, not found). Parallel rendering of the stock view is in TestDemoScene.
if nranks == 1:
    spheres = MolecularSpheres(Input=PDBReader(FileName=slt.data_path("1hvr.pdb")), Level=2)
    view = CreateRenderView()
    view.ViewSize = [400, 300]
    view.OrientationAxesVisibility = 0
    disp = Show(spheres, view)
    ColorBy(disp, ("POINTS", "Colors"))
    disp.MapScalars = 0
    ResetCamera(view)
    png = slt.temp_path("MolecularSpheres_colors_np%d.png" % nranks)
    SaveScreenshot(png, view)
    img = slt.read_png(png)[..., :3].astype(int)
    red = numpy.sum((img[..., 0] > 100) & (img[..., 0] > 3 * img[..., 1]) & (img[..., 0] > 3 * img[..., 2]))
    blue = numpy.sum((img[..., 2] > 100) & (img[..., 2] > 3 * img[..., 0]) & (img[..., 2] > 3 * img[..., 1]))
    slt.check(red > 200 and blue > 200, "1hvr.pdb: MapScalars off: %d red, %d blue pixels" % (red, blue))
print("TestMolecularSpheres np%d: OK (1e7 offset deviation %.3g)" % (nranks, dev))
