"""Molecular spheres benchmark: the steps run by Benchmarks/spheres_benchmark.sh.

  python3  spheres_bench.py generate WORK        atoms: adk_open.pdb + random 100k / 1M (npz)
  $PY      spheres_bench.py anchors  WORK        optimized PyPI VTK: vtkGlyph3D + vtkSphereSource,
                                                 vtkMoleculeToAtomBallFilter, UV error table
  pvpython spheres_bench.py ours     WORK PLUGIN this plugin's MolecularSpheres, icosphere error table
  python3  spheres_bench.py report   WORK OUTDIR spheres.md / spheres.json

Error: the exact max distance from a mesh inscribed in the unit sphere to the
sphere, max over its triangles of 1 - (plane distance if the triangle is not
obtuse, else the longest edge's midpoint norm): the closed form of
Filters/Core/slSphereTessellation.h, applied here in numpy to every mesh alike
(ours and VTK's). World error = that times the largest radius.
"""
import json
import os
import sys
import time

import numpy

ELEMENTS = [(1, 1.20, 0.45), (6, 1.70, 0.32), (7, 1.55, 0.09), (8, 1.52, 0.12), (16, 1.80, 0.02)]
# (name, atoms or None for the PDB file, icosphere level = the error all methods must meet)
SYSTEMS = [("adk_open.pdb", None, 3), ("random_100k", 100000, 2), ("random_1M", 1000000, 1)]
REPEATS = 3
# World tolerances (unit sphere) of the per-mode triangle-count sweep, and our
# tolerance-mode configurations (SphereFamily, SpherePlacement).
TOLS = [float(t) for t in numpy.geomspace(2e-4, 0.1, 19)]
DEFAULT_CONFIG = "fewest triangles (hulls + geodesic), balanced (the default: Auto)"
CONFIGS = [("icosphere levels, inscribed", "Icosphere Levels", "Inscribed"),
           ("icosphere levels, balanced", "Icosphere Levels", "Balanced"),
           ("geodesic, inscribed", "Geodesic Frequencies", "Inscribed"),
           ("geodesic, balanced", "Geodesic Frequencies", "Auto"),
           ("fewest triangles (hulls + geodesic), inscribed", "Fewest Triangles", "Inscribed"),
           (DEFAULT_CONFIG, "Fewest Triangles", "Auto")]
if os.environ.get("SPHERES_BENCH_QUICK"):
    SYSTEMS = SYSTEMS[:1]
    TOLS = TOLS[len(TOLS) // 2::3]


def mesh_error(points, tris):
    """Exact max distance to the unit sphere of an inscribed triangle mesh."""
    p = numpy.asarray(points, dtype=numpy.float64)
    p = p / numpy.linalg.norm(p, axis=1)[:, None]  # corners exactly on the sphere
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    l0 = ((b - c) ** 2).sum(1)
    l1 = ((c - a) ** 2).sum(1)
    l2 = ((a - b) ** 2).sum(1)
    lmax = numpy.maximum(numpy.maximum(l0, l1), l2)
    obtuse = lmax >= (l0 + l1 + l2 - lmax)
    n = numpy.cross(a - b, c - a)
    nn = numpy.linalg.norm(n, axis=1)
    ok = nn > 1e-300
    h = numpy.where(ok, numpy.abs((n * a).sum(1)) / numpy.where(ok, nn, 1.0), 1.0)
    gap = numpy.where(obtuse, 1.0 - numpy.sqrt(numpy.maximum(0.0, 1.0 - lmax / 4.0)), 1.0 - h)
    return float(gap[ok | obtuse].max())


def polydata_triangles(pd):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    polys = pd.GetPolys()
    off = vtk_to_numpy(polys.GetOffsetsArray())
    conn = vtk_to_numpy(polys.GetConnectivityArray())
    assert numpy.all(numpy.diff(off) == 3), "not all triangles"
    return conn.reshape(-1, 3).astype(numpy.int64)


def load_atoms(work, name):
    z = numpy.load(os.path.join(work, name + ".npz"))
    return z["points"], z["radius"], z["atomic"], z["rgb"]


# ---------------------------------------------------------------- generate
def generate(work):
    os.makedirs(work, exist_ok=True)
    here = os.path.dirname(os.path.abspath(__file__))
    pdb = os.path.join(here, "..", "Testing", "Data", "adk_open.pdb")
    # adk_open.pdb through a tiny PDB ATOM parser (positions, element): the same
    # atoms every step sees; radii from the same van der Waals table as the demo scene.
    rad = {z: r for z, r, _ in ELEMENTS}
    sym = {"H": 1, "C": 6, "N": 7, "O": 8, "S": 16}
    pts, zs = [], []
    for line in open(pdb):
        if line.startswith(("ATOM", "HETATM")):
            pts.append([float(line[30:38]), float(line[38:46]), float(line[46:54])])
            e = (line[76:78].strip() or line[12:14].strip()[:1]).upper()
            zs.append(sym.get(e, 6))
    systems = {"adk_open.pdb": (numpy.array(pts), numpy.array(zs))}
    rng = numpy.random.default_rng(1)
    for name, n, _ in SYSTEMS:
        if n is None:
            continue
        w = numpy.array([e[2] for e in ELEMENTS])
        zsel = rng.choice(len(ELEMENTS), size=n, p=w / w.sum())
        side = (n / 0.1) ** (1.0 / 3.0)  # protein-like: ~0.1 atoms per cubic Angstrom
        systems[name] = (rng.uniform(0, side, size=(n, 3)), numpy.array([ELEMENTS[i][0] for i in zsel]))
    for name, (p, z) in systems.items():
        r = numpy.array([rad.get(int(v), 1.7) for v in z])
        rgb = numpy.array([[(v * 37) % 256, (v * 91) % 256, (v * 53) % 256] for v in z], dtype=numpy.uint8)
        numpy.savez(os.path.join(work, name + ".npz"), points=p, radius=r, atomic=z, rgb=rgb)
        print("generated %s: %d atoms" % (name, len(r)))


# ---------------------------------------------------------------- anchors
def uv_sphere(theta, phi):
    from vtkmodules.vtkFiltersSources import vtkSphereSource
    s = vtkSphereSource()
    s.SetRadius(1.0)
    s.SetThetaResolution(theta)
    s.SetPhiResolution(phi)
    s.Update()
    return s


_uv_cache = {}


def uv_error(theta, phi):
    key = (theta, phi)
    if key not in _uv_cache:
        from vtkmodules.util.numpy_support import vtk_to_numpy
        out = uv_sphere(theta, phi).GetOutput()
        t = polydata_triangles(out)
        _uv_cache[key] = (mesh_error(vtk_to_numpy(out.GetPoints().GetData()), t), len(t))
    return _uv_cache[key]


def best_uv(target, square=False):
    """Fewest-triangle vtkSphereSource (theta, phi) with error <= target.

    Searched over theta in [1.1, 2.0] x a lower bound t_lb (the sagitta of the
    equator's edges, 1 - cos(pi/theta), cannot exceed the error);
    for each theta the smallest phi by bisection (the error falls with phi).
    square: theta = phi (what vtkMoleculeToAtomBallFilter's Resolution sets).
    """
    import math
    t_lb = max(3, int(math.floor(math.pi / math.acos(1.0 - target))) - 1)
    p_lb = max(3, int(math.floor(math.pi / (2 * math.acos(1.0 - target)))))
    if square:
        r = min(t_lb, p_lb)
        while uv_error(r, r)[0] > target:
            r += 1
        e, n = uv_error(r, r)
        return dict(theta=r, phi=r, error=e, triangles=n)
    best = None
    prev = None
    # The optimum sits near theta = 1.5 t_lb (about 2.1 phi) at every level
    # measured; [1.1, 2.0] t_lb brackets it with margin.
    for t in range(max(3, int(1.1 * t_lb) - 2), int(2.0 * t_lb) + 4):
        if best is not None and 4 * t > best["triangles"]:
            break
        if prev is not None and uv_error(t, prev)[0] <= target:
            # More theta never needs more phi: walk down from the previous theta's phi.
            hi = prev
            while hi > 3 and uv_error(t, hi - 1)[0] <= target:
                hi -= 1
        else:
            hi = p_lb
            while uv_error(t, hi)[0] > target and hi < 8192:
                hi *= 2
            if uv_error(t, hi)[0] > target:
                continue
            lo = max(3, min(p_lb, hi // 2))
            while lo < hi:
                mid = (lo + hi) // 2
                if uv_error(t, mid)[0] <= target:
                    hi = mid
                else:
                    lo = mid + 1
        prev = hi
        e, n = uv_error(t, hi)
        if best is None or n < best["triangles"]:
            best = dict(theta=t, phi=hi, error=e, triangles=n)
    return best


def icosphere_errors():
    # Icosphere reference values computed by the `ours` step (ico_levels.json).
    pass


def timed(fn, repeats=REPEATS):
    """(best wall seconds, best process CPU seconds, last output)."""
    best = cpu = None
    out = None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
        best = dt if best is None else min(best, dt)
        cpu = dc if cpu is None else min(cpu, dc)
    return best, cpu, out


def anchors(work):
    import vtk
    from vtkmodules.util.numpy_support import numpy_to_vtk
    levels = json.load(open(os.path.join(work, "ico_levels.json")))
    path = os.path.join(work, "anchors.json")
    if os.path.exists(path):  # a later round: the table is done, time again
        res = json.load(open(path))
    else:
        res = dict(vtk_version=vtk.vtkVersion.GetVTKVersion(), table=[], rounds=[])
    res["systems"] = []
    for lv in levels if not res["table"] else []:
        uv = best_uv(lv["error"])
        sq = best_uv(lv["error"], square=True)
        uvb = best_uv(lv["balanced_error"])
        res["table"].append(dict(level=lv["level"], ico_triangles=lv["triangles"], ico_error=lv["error"],
                                 uv=uv, uv_square=sq, balanced_error=lv["balanced_error"], uv_at_balanced=uvb))
        print("level %d: ico %d tris err %.3g | UV %dx%d %d tris err %.3g | square %d: %d tris" % (
            lv["level"], lv["triangles"], lv["error"], uv["theta"], uv["phi"], uv["triangles"],
            uv["error"], sq["theta"], sq["triangles"]), flush=True)
    if "sweep" not in res:
        res["sweep"] = []
        for tol in TOLS:
            uv = best_uv(tol)
            # The same UV sphere pushed out like our Balanced placement: its
            # two-sided error is e/(2-e), so it may have e up to 2 tol/(1+tol).
            uvb = best_uv(2 * tol / (1 + tol))
            res["sweep"].append(dict(tol=tol, uv=uv, uv_balanced=uvb))
        print("sweep: UV spheres for %d tolerances" % len(TOLS), flush=True)
    sweep_path = os.path.join(work, "sweep.json")
    if "front" not in res and os.path.exists(sweep_path):
        # The meshes the default configuration chose in the sweep (ours ran
        # first): the best UV sphere at each one's inscribed and balanced error.
        res["front"] = []
        seen = set()
        for row in json.load(open(sweep_path)):
            o = row["ours"][DEFAULT_CONFIG]
            if o["triangles"] in seen:
                continue
            seen.add(o["triangles"])
            res["front"].append(dict(triangles=o["triangles"], error=o["inscribed_error"],
                                     balanced_error=o["measured_error"], uv=best_uv(o["inscribed_error"]),
                                     uv_at_balanced=best_uv(o["measured_error"])))
        res["front"].sort(key=lambda x: x["triangles"])
        print("front: UV spheres for %d meshes" % len(res["front"]), flush=True)
    for name, n, level in SYSTEMS:
        p, r, z, rgb = load_atoms(work, name)
        target = next(l["error"] for l in levels if l["level"] == level)
        uv = best_uv(target)
        sq = best_uv(target, square=True)
        pd = vtk.vtkPolyData()
        pts = vtk.vtkPoints()
        pts.SetData(numpy_to_vtk(p.astype(numpy.float32), deep=True))
        pd.SetPoints(pts)
        ra = numpy_to_vtk(r.astype(numpy.float32), deep=True)
        ra.SetName("radius")
        ca = numpy_to_vtk(rgb, deep=True)
        ca.SetName("rgb_colors")
        pd.GetPointData().AddArray(ra)
        pd.GetPointData().AddArray(ca)
        src = uv_sphere(uv["theta"], uv["phi"])
        g = vtk.vtkGlyph3D()
        g.SetInputData(pd)
        g.SetSourceConnection(src.GetOutputPort())
        g.SetScaleModeToScaleByScalar()
        g.SetScaleFactor(1.0)
        g.SetColorModeToColorByScalar()
        g.SetInputArrayToProcess(0, 0, 0, vtk.vtkDataObject.FIELD_ASSOCIATION_POINTS, "radius")
        g.SetInputArrayToProcess(3, 0, 0, vtk.vtkDataObject.FIELD_ASSOCIATION_POINTS, "rgb_colors")
        g.OrientOff()
        g.GeneratePointIdsOff()

        def run_glyph():
            g.Modified()
            g.Update()
            return g.GetOutput()
        dt, dc, out = timed(run_glyph, 2 if len(r) > 200000 else REPEATS)
        tris = out.GetNumberOfPolys()
        entry = dict(name=name, atoms=int(len(r)), target_error=target * float(r.max()),
                     glyph=dict(theta=uv["theta"], phi=uv["phi"], seconds=dt, cpu_seconds=dc, triangles=int(tris),
                                tri_per_s=tris / dt, bytes_per_tri=out.GetActualMemorySize() * 1024.0 / tris,
                                max_error=uv["error"] * float(r.max()),
                                has_colors=out.GetPointData().GetScalars() is not None,
                                has_normals=out.GetPointData().GetNormals() is not None))
        print("%s glyph %dx%d: %.3f s, %d tris, %.3g tri/s" % (name, uv["theta"], uv["phi"], dt, tris, tris / dt),
              flush=True)
        del out
        g.RemoveAllInputs()
        del g
        # vtkMoleculeToAtomBallFilter: one Resolution for theta and phi (square UV sphere).
        if len(r) <= 100000:
            mol = vtk.vtkMolecule()
            zarr = numpy_to_vtk(z.astype(numpy.uint16), deep=True, array_type=vtk.VTK_UNSIGNED_SHORT)
            zarr.SetName("Atomic Numbers")
            mol.Initialize(pts, zarr, None)
            ab = vtk.vtkMoleculeToAtomBallFilter()
            ab.SetInputData(mol)
            ab.SetResolution(sq["theta"])
            ab.SetRadiusSource(vtk.vtkMoleculeToAtomBallFilter.VDWRadius)
            ab.SetRadiusScale(1.0)

            def run_ball():
                ab.Modified()
                ab.Update()
                return ab.GetOutput()
            dt, dc, out = timed(run_ball)
            tris = out.GetNumberOfPolys()
            entry["atom_ball"] = dict(resolution=sq["theta"], seconds=dt, cpu_seconds=dc, triangles=int(tris),
                                      tri_per_s=tris / dt,
                                      bytes_per_tri=out.GetActualMemorySize() * 1024.0 / max(tris, 1),
                                      max_error=sq["error"] * float(r.max()))
            print("%s atom ball %d: %.3f s, %d tris" % (name, sq["theta"], dt, tris), flush=True)
            del out, ab, mol
        else:
            entry["atom_ball"] = dict(skipped="1M atoms: vtkMoleculeToAtomBallFilter appends per atom; "
                                              "timed on 100k only (it takes minutes here)")
        res["systems"].append(entry)
        del pd, pts
    res["rounds"].append(res.pop("systems"))
    json.dump(res, open(path, "w"), indent=1)


# ---------------------------------------------------------------- ours
def ours(work, plugin):
    from paraview.simple import LoadPlugin, TrivialProducer, Delete
    from paraview import servermanager as sm
    from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
    from vtkmodules.vtkCommonDataModel import vtkPolyData
    from vtkmodules.vtkCommonCore import vtkPoints
    LoadPlugin(plugin, ns=globals())  # (an empty dict would count as no namespace)
    MolecularSpheres = globals()["MolecularSpheres"]
    # Icosphere error table: one atom of radius 1 at the origin per level.
    one = vtkPolyData()
    op = vtkPoints()
    op.SetDataTypeToDouble()
    op.InsertNextPoint(0, 0, 0)
    one.SetPoints(op)
    ra = numpy_to_vtk(numpy.array([1.0]), deep=True)
    ra.SetName("radius")
    one.GetPointData().AddArray(ra)
    tp = TrivialProducer()
    tp.GetClientSideObject().SetOutput(one)
    levels = []
    for level in range(6):
        m = MolecularSpheres(Input=tp, Level=level, GenerateColors=0, GenerateNormals=0,
                             OutputPointsPrecision="Double")
        out = sm.Fetch(m)
        t = polydata_triangles(out)
        e = mesh_error(vtk_to_numpy(out.GetPoints().GetData()), t)
        # Balanced placement: the same mesh at radius s; two-sided max distance.
        mb = MolecularSpheres(Input=tp, Level=level, GenerateColors=0, GenerateNormals=0,
                              OutputPointsPrecision="Double", SpherePlacement="Balanced")
        pb = vtk_to_numpy(sm.Fetch(mb).GetPoints().GetData())
        rb = numpy.linalg.norm(pb, axis=1)
        eb = max(float(rb.max()) - 1.0, 1.0 - float(rb.min()) * (1.0 - e))
        levels.append(dict(level=level, triangles=int(len(t)), error=e, balanced_error=eb))
        Delete(m)
        Delete(mb)
    json.dump(levels, open(os.path.join(work, "ico_levels.json"), "w"), indent=1)
    # Tolerance sweep: one atom of radius 1, World Tolerance = tol, each
    # configuration; the measured two-sided max distance of its output.
    sweep_path = os.path.join(work, "sweep.json")
    if not os.path.exists(sweep_path):
        sweep = []
        for tol in TOLS:
            row = dict(tol=tol, ours={})
            for label, family, placement in CONFIGS:
                m = MolecularSpheres(Input=tp, TessellationMode="World Tolerance", WorldTolerance=tol,
                                     SphereFamily=family, SpherePlacement=placement, GenerateColors=0,
                                     GenerateNormals=0, OutputPointsPrecision="Double")
                out = sm.Fetch(m)
                t = polydata_triangles(out)
                pp = vtk_to_numpy(out.GetPoints().GetData())
                e = mesh_error(pp, t)
                rr = numpy.linalg.norm(pp, axis=1)
                measured = max(float(rr.max()) - 1.0, 1.0 - float(rr.min()) * (1.0 - e))
                row["ours"][label] = dict(triangles=int(len(t)), measured_error=measured, inscribed_error=e)
                assert measured <= tol * (1 + 1e-9) + 1e-15, (label, tol, measured)
                Delete(m)
            sweep.append(row)
        json.dump(sweep, open(sweep_path, "w"), indent=1)
    res = []
    for name, n, level in SYSTEMS:
        p, r, z, rgb = load_atoms(work, name)
        pd = vtkPolyData()
        pts = vtkPoints()
        pts.SetData(numpy_to_vtk(p.astype(numpy.float32), deep=True))
        pd.SetPoints(pts)
        a = numpy_to_vtk(r.astype(numpy.float32), deep=True)
        a.SetName("radius")
        c = numpy_to_vtk(rgb, deep=True)
        c.SetName("rgb_colors")
        pd.GetPointData().AddArray(a)
        pd.GetPointData().AddArray(c)
        src = TrivialProducer()
        src.GetClientSideObject().SetOutput(pd)
        entry = dict(name=name, atoms=int(len(r)), level=level)
        target = levels[level]["error"] * float(r.max())
        # ours: Fixed Level, all threads; ours_1thread; ours_nopopulate: all
        # threads, fresh pages faulted one by one (the session-1 path);
        # ours_tolerance: World Tolerance = the same max error, default meshes
        # (fewest triangles: hulls + geodesic frequencies, balanced), all threads.
        # Cold rows: fresh output arrays every execution (ReuseOutputMemory off;
        # through the proxy ParaView keeps a shallow copy of the output anyway).
        # ours_warm: re-execution of the VTK algorithm itself (Modified + Update,
        # as the anchors run), writing into the previous output's arrays; its
        # first (cold) execution is not counted.
        variants = [("ours_1thread", dict(Level=level, NumberOfThreads=1, ReuseOutputMemory=0)),
                    ("ours", dict(Level=level, NumberOfThreads=0, ReuseOutputMemory=0)),
                    ("ours_nopopulate", dict(Level=level, NumberOfThreads=0, PopulateOutput=0,
                                             ReuseOutputMemory=0)),
                    ("ours_tolerance", dict(TessellationMode="World Tolerance", WorldTolerance=target,
                                            NumberOfThreads=0, ReuseOutputMemory=0)),
                    ("ours_warm", dict(Level=level, NumberOfThreads=0, ReuseOutputMemory=1))]
        for key, props in variants:
            threads = props["NumberOfThreads"]
            m = MolecularSpheres(Input=src, **props)
            direct = key == "ours_warm"
            if direct:
                m.UpdatePipeline()
                alg = m.GetClientSideObject()
            best = cpu = None
            reps = 2 if len(r) > 200000 else REPEATS
            for rep in range(reps + 1 if direct else reps):
                m.Seed = rep + 1  # any property change re-executes
                t0, c0 = time.perf_counter(), time.process_time()
                if direct:
                    alg.Modified()
                    alg.Update()
                else:
                    m.UpdatePipeline()
                dt, dc = time.perf_counter() - t0, time.process_time() - c0
                if direct and rep == 0:
                    continue  # the first direct execution still allocates fresh arrays
                best = dt if best is None else min(best, dt)
                cpu = dc if cpu is None else min(cpu, dc)
            info = m.GetDataInformation()
            tris = info.GetNumberOfCells()
            npts = info.GetNumberOfPoints()
            # Bytes written: float points and normals, uchar colours, 32-bit connectivity and offsets.
            written = 27.0 * npts + 12.0 * tris + 4.0 * (tris + 1)
            entry[key] = dict(seconds=best, cpu_seconds=cpu, triangles=int(tris), tri_per_s=tris / best,
                              bytes_per_tri=info.GetMemorySize() * 1024.0 / tris,
                              written_bytes_per_tri=written / tris, points_per_tri=npts / tris,
                              max_error=target,  # tolerance mode: bounded by it (core tests)
                              threads=threads or os.cpu_count())
            print("%s %s (threads %s): %.3f s, %d tris, %.3g tri/s, %.1f B/tri" % (
                name, key, threads or "all", best, tris, tris / best, info.GetMemorySize() * 1024.0 / tris), flush=True)
            Delete(m)
        Delete(src)
        del pd, pts
        res.append(entry)
    path = os.path.join(work, "ours.json")
    rounds = json.load(open(path)) if os.path.exists(path) else []
    rounds.append(res)
    json.dump(rounds, open(path, "w"), indent=1)


# ---------------------------------------------------------------- report
def report(work, outdir):
    levels = json.load(open(os.path.join(work, "ico_levels.json")))
    anc = json.load(open(os.path.join(work, "anchors.json")))
    # Rounds alternate ours / anchors; each method keeps its fastest round.
    def fastest(entries):
        out = {}
        for e in entries:
            o = out.setdefault(e["name"], json.loads(json.dumps(e)))
            for k, v in e.items():
                if isinstance(v, dict) and "seconds" in v and v["seconds"] < o[k]["seconds"]:
                    o[k] = v
        return out
    our_rounds = json.load(open(os.path.join(work, "ours.json")))
    mine = fastest([e for r in our_rounds for e in r])
    anc["systems"] = list(fastest([e for r in anc["rounds"] for e in r]).values())
    nrounds = min(len(our_rounds), len(anc["rounds"]))
    lines = ["# Molecular spheres benchmark", "",
             "Command: `Benchmarks/spheres_benchmark.sh` (one run, all columns side by side). "
             "Ours: this plugin's MolecularSpheres in pvpython (Debian ParaView 5.11; the filter is "
             "built -O3). Anchors: vtkGlyph3D + vtkSphereSource and vtkMoleculeToAtomBallFilter from "
             "the optimized PyPI VTK %s. Every method meets the same maximum error (the icosphere "
             "level's, times the largest radius); VTK's UV sphere is the fewest-triangle "
             "(theta, phi) meeting it. Times are the best of %d runs; the machine has %d cores and is "
             "shared, so timings are noisy: %d alternating rounds (ours, then the anchors), each "
             "method's fastest kept." % (anc["vtk_version"], REPEATS, os.cpu_count(), nrounds), "",
             "## Error versus triangles (unit sphere; exact max distance to the sphere)", "",
             "| level | icosphere triangles | inscribed error | error x triangles | best UV (theta x phi) at that error | UV triangles | ico / UV | square UV (atom ball) | its triangles | ico / square UV | balanced error | best UV at the balanced error | ico balanced / UV |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    summary = dict(table=[], systems=[], targets={})
    for row in anc["table"]:
        uv, sq = row["uv"], row["uv_square"]
        ratio = row["ico_triangles"] / uv["triangles"]
        ub = row["uv_at_balanced"]
        rsq = row["ico_triangles"] / sq["triangles"]
        rb = row["ico_triangles"] / ub["triangles"]
        lines.append("| %d | %d | %.4g | %.2f | %d x %d (err %.4g) | %d | %.3f | %d (err %.4g) | %d | %.3f | %.4g | %d x %d: %d | %.3f |" % (
            row["level"], row["ico_triangles"], row["ico_error"], row["ico_error"] * row["ico_triangles"],
            uv["theta"], uv["phi"], uv["error"], uv["triangles"], ratio, sq["theta"], sq["error"],
            sq["triangles"], rsq, row["balanced_error"], ub["theta"], ub["phi"], ub["triangles"], rb))
        summary["table"].append(dict(row, ico_over_uv=ratio, ico_over_square_uv=rsq, balanced_ico_over_uv=rb))
    if anc.get("front"):
        lines += ["", "The default tolerance meshes (fewest triangles: hulls of N spread points, 2N-4 "
                  "triangles, and geodesic frequencies), each mesh the World Tolerance sweep below chose, "
                  "measured from the filter's output:", "",
                  "| triangles | inscribed error | error x triangles | best UV at that error | ours / UV | "
                  "balanced error | best UV at the balanced error | ours balanced / UV |",
                  "|---|---|---|---|---|---|---|---|"]
        for row in anc["front"]:
            uv, ub = row["uv"], row["uv_at_balanced"]
            lines.append("| %d | %.4g | %.2f | %d x %d: %d | %.3f | %.4g | %d x %d: %d | %.3f |" % (
                row["triangles"], row["error"], row["error"] * row["triangles"], uv["theta"], uv["phi"],
                uv["triangles"], row["triangles"] / uv["triangles"], row["balanced_error"], ub["theta"],
                ub["phi"], ub["triangles"], row["triangles"] / ub["triangles"]))
        summary["front_table"] = anc["front"]
    lines += ["", "## Systems", "",
              "| system | atoms | max error (A) | method | triangles | wall s | Mtri/s (wall) | CPU s | Mtri per CPU s | bytes/tri | ours: tri/s ratio (wall) | ours: tri per CPU-s ratio |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in anc["systems"]:
        o = mine[s["name"]]
        rows = [("ours (all threads)", o["ours"]), ("ours (1 thread)", o["ours_1thread"]),
                ("ours, no populate (session 1's path, all threads)", o["ours_nopopulate"]),
                ("ours, World Tolerance = same error (fewest triangles, balanced; all threads)", o["ours_tolerance"]),
                ("ours WARM: re-execution, same atoms, into the previous output's memory (all threads)",
                 o["ours_warm"]),
                ("vtkGlyph3D + vtkSphereSource %dx%d (1 thread)" % (s["glyph"]["theta"], s["glyph"]["phi"]), s["glyph"])]
        ab = s["atom_ball"]
        if "skipped" not in ab:
            rows.append(("vtkMoleculeToAtomBallFilter res %d" % ab["resolution"], ab))
        sysent = dict(name=s["name"], atoms=s["atoms"], methods={})
        for label, m in rows:
            tri_ratio = o["ours"]["tri_per_s"] / m["tri_per_s"]
            tpc = lambda x: x["triangles"] / max(x["cpu_seconds"], 1e-9)
            cpu_ratio = tpc(o["ours"]) / tpc(m)
            lines.append("| %s | %d | %.4g | %s | %d | %.4f | %.1f | %.4f | %.1f | %.1f | %.2f | %.2f |" % (
                s["name"], s["atoms"], m["max_error"], label, m["triangles"], m["seconds"],
                m["tri_per_s"] / 1e6, m["cpu_seconds"], tpc(m) / 1e6, m["bytes_per_tri"], tri_ratio, cpu_ratio))
            sysent["methods"][label] = dict(m, ours_tri_per_s_ratio=tri_ratio, ours_tri_per_cpu_s_ratio=cpu_ratio)
        if "skipped" in ab:
            lines.append("| %s | %d | | vtkMoleculeToAtomBallFilter | skipped: %s | | | | | | | |" % (
                s["name"], s["atoms"], ab["skipped"]))
        summary["systems"].append(sysent)
    # Same max error, whole system: wall time of ours (tolerance mode) vs the anchors.
    lines += ["", "Same maximum error, whole system (wall time; ours in World Tolerance mode with the default "
              "meshes, all threads, vs each anchor as VTK makes it):", ""]
    for s in anc["systems"]:
        o = mine[s["name"]]["ours_tolerance"]
        parts = ["vtkGlyph3D %.3f s -> %.3f" % (s["glyph"]["seconds"], o["seconds"] / s["glyph"]["seconds"])]
        if "skipped" not in s["atom_ball"]:
            parts.append("vtkMoleculeToAtomBallFilter %.3f s -> %.3f" % (
                s["atom_ball"]["seconds"], o["seconds"] / s["atom_ball"]["seconds"]))
        lines.append("- %s: ours %.3f s, %d triangles (max error bound %.4g); %s" % (
            s["name"], o["seconds"], o["triangles"], o["max_error"], "; ".join(parts)))
    # Per-mode triangle counts: the tolerance sweep.
    sweep = json.load(open(os.path.join(work, "sweep.json")))
    asw = {round(r["tol"], 15): r for r in anc["sweep"]}
    lines += ["", "## Triangles per mode at equal max error (unit sphere, World Tolerance sweep)", "",
              "Each configuration's filter output for one atom of radius 1 at World Tolerance = tol "
              "(its measured two-sided max distance, checked <= tol), against VTK's fewest-triangle "
              "(theta, phi) UV sphere meeting tol as VTK makes it (inscribed), and against the same UV "
              "sphere pushed out like our Balanced placement (like for like). Screen Tolerance is this "
              "sweep per atom, with tol = PixelTolerance / (the pixels per world unit bound of the atom); "
              "Fixed Level is the level table above.", "",
              "| tol | UV | UV balanced | " + " | ".join(c[0] for c in CONFIGS) + " |",
              "|---|---|---|" + "---|" * len(CONFIGS)]
    per = {c[0]: [] for c in CONFIGS}
    perb = {c[0]: [] for c in CONFIGS}
    for row in sweep:
        a = asw[round(row["tol"], 15)]
        cells = []
        for c in CONFIGS:
            t = row["ours"][c[0]]["triangles"]
            per[c[0]].append(t / a["uv"]["triangles"])
            perb[c[0]].append(t / a["uv_balanced"]["triangles"])
            cells.append("%d (%.2f)" % (t, t / a["uv"]["triangles"]))
        lines.append("| %.3g | %d | %d | %s |" % (row["tol"], a["uv"]["triangles"], a["uv_balanced"]["triangles"],
                                                 " | ".join(cells)))
    lines += ["", "| configuration | ours / UV: median | max | ours / balanced UV: median | max |", "|---|---|---|---|---|"]
    mode_summary = {}
    for c in CONFIGS:
        v, vb = sorted(per[c[0]]), sorted(perb[c[0]])
        mode_summary[c[0]] = dict(median=v[len(v) // 2], max=v[-1], median_vs_balanced_uv=vb[len(vb) // 2],
                                  max_vs_balanced_uv=vb[-1])
        lines.append("| %s | %.3f | %.3f | %.3f | %.3f |" % (c[0], v[len(v) // 2], v[-1], vb[len(vb) // 2], vb[-1]))
    summary["tolerance_sweep"] = dict(rows=sweep, uv=anc["sweep"], summary=mode_summary)
    dflt_ratios = [(r["ours"][DEFAULT_CONFIG]["triangles"] / asw[round(r["tol"], 15)]["uv"]["triangles"], r)
                   for r in sweep]
    dflt_max, dflt_row = max(dflt_ratios, key=lambda x: x[0])
    # The equilateral bound.
    import math
    eq = 8 * math.pi / (3 * math.sqrt(3))
    uvet = [r["uv"]["error"] * r["uv"]["triangles"] for r in anc["table"]]
    lines += ["", "Bound: an inscribed triangle of circumradius rc has error 1 - sqrt(1 - rc^2) ~ rc^2/2; the "
              "equilateral one covers the most area, (3 sqrt 3 / 4) rc^2, so T triangles covering 4 pi need "
              "error x T >= 8 pi / (3 sqrt 3) = %.3f. Measured error x triangles: icosphere levels %s; geodesic "
              "frequencies 5.0-5.1 (core test TestSphereTessellation prints them); VTK's best UV sphere %s "
              "(-> pi^2 = 9.87). So an inscribed mesh cannot go below ~%.2f of the UV sphere, and the "
              "geodesic family reaches ~%.2f. The hulls (4..124 triangles) have error x triangles 2.7-5.3: "
              "below the bound at the coarsest meshes, where the UV sphere is far from its limit too "
              "(and the bound's small-triangle approximation does not hold)." % (
                  eq, ", ".join("%.2f" % (r["ico_error"] * r["ico_triangles"]) for r in anc["table"]),
                  ", ".join("%.2f" % v for v in uvet), eq / uvet[-1], 5.05 / uvet[-1])]
    # Targets.
    g = [mine[s["name"]]["ours"]["tri_per_s"] / s["glyph"]["tri_per_s"] for s in anc["systems"]]
    g1 = [mine[s["name"]]["ours_1thread"]["tri_per_s"] / s["glyph"]["tri_per_s"] for s in anc["systems"]]
    gc = [(mine[s["name"]]["ours_1thread"]["triangles"] / mine[s["name"]]["ours_1thread"]["cpu_seconds"]) /
          (s["glyph"]["triangles"] / s["glyph"]["cpu_seconds"]) for s in anc["systems"]]
    gnp = [mine[s["name"]]["ours_nopopulate"]["tri_per_s"] / s["glyph"]["tri_per_s"] for s in anc["systems"]]
    gw = [mine[s["name"]]["ours_warm"]["tri_per_s"] / s["glyph"]["tri_per_s"] for s in anc["systems"]]
    load = open("/proc/loadavg").read().split()[:3]
    tri = [r["ico_triangles"] / r["uv"]["triangles"] for r in anc["table"]]
    trisq = [r["ico_triangles"] / r["uv_square"]["triangles"] for r in anc["table"]]
    trib = [r["ico_triangles"] / r["uv_at_balanced"]["triangles"] for r in anc["table"]]
    summary["targets"] = dict(
        tri_per_s_vs_glyph_min=min(g), tri_per_s_vs_glyph_1thread_min=min(g1),
        tri_per_cpu_s_vs_glyph_1thread_min=min(gc), target_tri_per_s=10.0, loadavg=load,
        ico_over_uv_triangles_max=max(tri), ico_over_square_uv_triangles_max=max(trisq),
        balanced_ico_over_uv_triangles_max=max(trib), target_ico_over_uv=0.5,
        tri_per_s_vs_glyph_before_min=min(gnp), warm_tri_per_s_vs_glyph_min=min(gw),
        tolerance_modes=mode_summary, default_tolerance_config=DEFAULT_CONFIG,
        default_over_uv_triangles_max=dflt_max, default_over_uv_triangles_max_tol=dflt_row["tol"])
    lines += ["", "## Targets", "",
              "- triangles/s vs vtkGlyph3D (target >= 10x), per system (%s): wall, all threads: %s; "
              "wall, 1 thread: %s; triangles per CPU-second, 1 thread (robust to load): %s -> %s" % (
                  ", ".join(s["name"] for s in anc["systems"]),
                  ", ".join("%.1fx" % v for v in g), ", ".join("%.1fx" % v for v in g1),
                  ", ".join("%.1fx" % v for v in gc), "met" if min(g) >= 10 else "NOT met (wall, all threads)"),
              "- triangles at equal max error vs VTK's UV sphere (target <= 0.5), the tolerance modes with "
              "their defaults (World and Screen Tolerance; %s): max over the %d tolerances of the sweep "
              "%.3f (at tol %.3g: %d vs UV %d), median %.3f -> %s" % (
                  DEFAULT_CONFIG, len(sweep), dflt_max, dflt_row["tol"],
                  dflt_row["ours"][DEFAULT_CONFIG]["triangles"], asw[round(dflt_row["tol"], 15)]["uv"]["triangles"],
                  mode_summary[DEFAULT_CONFIG]["median"], "met" if dflt_max <= 0.5 else "NOT met"),
              "- the other configurations, median / max over the tolerances: %s" % "; ".join(
                  "%s %.3f / %.3f" % (k, v["median"], v["max"]) for k, v in mode_summary.items()
                  if k != DEFAULT_CONFIG),
              "- threads: vtkGlyph3D (VTK 9.2.6) is serial, 1 thread (its CPU time equals its wall time above); "
              "ours 'all threads' = %d threads (std::thread, NumberOfThreads 0), 'ours (1 thread)' is the "
              "same-thread-count comparison" % os.cpu_count(),
              "- before (session 1's path: no MADV_POPULATE_WRITE, all threads) vs glyph: %s" % (
                  ", ".join("%.1fx" % v for v in gnp)),
              "- the ratios above are COLD: every execution writes fresh output arrays (vtkGlyph3D "
              "likewise, every execution). WARM, separately: re-executing our VTK algorithm with the "
              "same atoms (MD time steps; Modified + Update like the anchors) writes into the previous "
              "output's arrays (ReuseOutputMemory; unchanged connectivity, offsets and normals are not "
              "rewritten) vs vtkGlyph3D re-executed the same way: %s. In a ParaView pipeline with a "
              "representation the output is shallow-copied downstream, so there it is always cold" % (
                  ", ".join("%.1fx" % v for v in gw)),
              "- load average when the report was written: %s (2 cores, shared with other builds)" % " ".join(load),
              "- icosphere / UV-sphere triangles at equal max error (target <= 0.5):",
              "  - inscribed icosphere vs VTK's best (theta, phi) UV sphere: %s -> %s" % (
                  ", ".join("L%d %.3f" % (r["level"], v) for r, v in zip(anc["table"], tri)),
                  "met" if max(tri) <= 0.5 else "NOT met (like for like, both inscribed)"),
              "  - inscribed icosphere vs the square UV sphere (theta = phi, vtkMoleculeToAtomBallFilter's "
              "Resolution): %s -> %s" % (", ".join("L%d %.3f" % (r["level"], v) for r, v in zip(anc["table"], trisq)),
                                        "met" if max(trisq) <= 0.5 else "NOT met at every level"),
              "  - balanced icosphere (SpherePlacement Balanced) vs VTK's best UV sphere (as VTK makes it, "
              "inscribed): %s -> %s" % (", ".join("L%d %.3f" % (r["level"], v) for r, v in zip(anc["table"], trib)),
                                       "met" if max(trib) <= 0.5 else "NOT met"),
              "", "Bytes per triangle: the output's GetActualMemorySize over its triangles (points, "
              "normals, colours, cells). Ours: float points, float normals, uchar colours, 32-bit "
              "cell arrays; VTK's glyph output: float points and normals, uchar colours, 64-bit cells. "
              "Written by ours per triangle: %s (points/triangle %s: each shared vertex written once; "
              "12 B connectivity + 4 B offsets + (12 points + 12 normals + 3 colours) per point)." % (
                  ", ".join("%s %.2f B" % (n, mine[n]["ours"]["written_bytes_per_tri"]) for n in mine),
                  ", ".join("%.3f" % mine[n]["ours"]["points_per_tri"] for n in mine))]
    os.makedirs(outdir, exist_ok=True)
    open(os.path.join(outdir, "spheres.md"), "w").write("\n".join(lines) + "\n")
    json.dump(dict(summary, raw=dict(levels=levels, anchors=anc, ours_rounds=our_rounds)),
              open(os.path.join(outdir, "spheres.json"), "w"), indent=1)
    print("\n".join(lines))


if __name__ == "__main__":
    step = sys.argv[1]
    if step == "generate":
        generate(sys.argv[2])
    elif step == "anchors":
        anchors(sys.argv[2])
    elif step == "ours":
        ours(sys.argv[2], sys.argv[3])
    elif step == "report":
        report(sys.argv[2], sys.argv[3])
    else:
        sys.exit("unknown step " + step)
