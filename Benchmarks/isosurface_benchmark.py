"""Isosurface benchmark driver (run by isosurface_benchmark.sh with the
optimized-VTK python). Side by side in one run, each measurement in its own
process (so peak RSS is that run's): our core (C++ driver from the build dir),
our filter in pvpython with the plugin (Debian's -O0 VTK around our -O3 code),
and vtkFlyingEdges3D / vtkSynchronizedTemplates3D / vtkMarchingCubes of the
optimized PyPI VTK, at 1 and 2 threads, normals on, on:
  sines256 / sines512: f = sin(a x) + sin(1.1 a y) + sin(0.9 a z), a = 12 pi on
                       [0, 1]^3, iso 0.3 (float32)
  glycine:            Testing/Data/glycine_density.cube (64x56x48), iso 0.05
Writes Benchmarks/results/isosurface.json and .md.

    python isosurface_benchmark.py BUILD_DIR [--quick]
    python isosurface_benchmark.py --vtk-run FILTER RAW NX NY NZ ISO THREADS REPEAT   (internal)
"""
import json
import os
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def vtk_run(argv):
    import numpy as np
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk, vtk_to_numpy
    name, raw = argv[0], argv[1]
    nx, ny, nz = int(argv[2]), int(argv[3]), int(argv[4])
    iso, threads, repeat = float(argv[5]), int(argv[6]), int(argv[7])
    img = vtk.vtkImageData()
    img.SetDimensions(nx, ny, nz)
    a = vtk.vtkFloatArray()
    a.SetNumberOfTuples(nx * ny * nz)
    with open(raw, "rb") as fh:  # straight into the VTK array: no temporary copy
        fh.readinto(memoryview(vtk_to_numpy(a)).cast("B"))
    a.SetName("s")
    img.GetPointData().SetScalars(a)
    loaded = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    smp = vtk.vtkSMPTools
    if threads > 1:
        smp.SetBackend("STDThread")
    smp.Initialize(threads)
    best = bestcpu = 1e30
    out = None
    for _ in range(repeat):
        flt = getattr(vtk, name)()
        flt.SetInputData(img)
        flt.SetValue(0, iso)
        flt.SetComputeNormals(1)
        flt.SetComputeScalars(0)
        if hasattr(flt, "SetComputeGradients"):
            flt.SetComputeGradients(0)
        out = None
        c0 = time.process_time()
        t0 = time.perf_counter()
        flt.Update()
        best = min(best, time.perf_counter() - t0)
        bestcpu = min(bestcpu, time.process_time() - c0)
        if _ == 0:
            first, firstcpu = time.perf_counter() - t0, time.process_time() - c0
        out = flt.GetOutput()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    nt = out.GetNumberOfCells()
    rec = {"ms": best * 1e3, "cpu_ms": bestcpu * 1e3, "first_ms": first * 1e3, "first_cpu_ms": firstcpu * 1e3,
           "points": out.GetNumberOfPoints(), "triangles": nt, "peak_rss_kib": peak,
           "loaded_rss_kib": loaded, "backend": smp.GetBackend()}
    # Outside the timing: zero-area triangles and edges not shared by exactly two.
    if nt and nt < 8_000_000:
        p = vtk_to_numpy(out.GetPoints().GetData()).astype(np.float64)
        t = vtk_to_numpy(out.GetPolys().GetConnectivityArray()).reshape(-1, 3).astype(np.int64)
        ar = np.linalg.norm(np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]), axis=1)
        rec["zero_area_triangles"] = int((ar == 0).sum())
        e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
        _, cnt = np.unique(e[:, 0] * (len(p) + 1) + e[:, 1], return_counts=True)
        rec["edges_not_shared_by_two"] = int((cnt != 2).sum())
    print(json.dumps(rec))


PV_SCRIPT = r"""
import json, os, resource, sys, time
import numpy as np
from paraview.simple import *
from paraview import servermanager as sm
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.util.numpy_support import numpy_to_vtk
raw, nx, ny, nz, iso, repeat = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5]), int(sys.argv[6])
LoadPlugin(os.environ["SORTLAST_PLUGIN"], ns=globals())
img = vtkImageData(); img.SetDimensions(nx, ny, nz)
from vtkmodules.vtkCommonCore import vtkFloatArray
from vtkmodules.util.numpy_support import vtk_to_numpy
a = vtkFloatArray(); a.SetNumberOfTuples(nx * ny * nz)
with open(raw, "rb") as fh:
    fh.readinto(memoryview(vtk_to_numpy(a)).cast("B"))
a.SetName("s"); img.GetPointData().SetScalars(a)
tp = TrivialProducer(); tp.GetClientSideObject().SetOutput(img)
loaded = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
best = bestcpu = 1e30
for r in range(repeat):
    m = MarchingCubesIsosurface(Input=tp, ContourValues=[iso], ComputeNormals=1, ComputeScalars=0)
    c0 = time.process_time(); t0 = time.perf_counter(); m.UpdatePipeline()
    best = min(best, time.perf_counter() - t0); bestcpu = min(bestcpu, time.process_time() - c0)
    if r == 0:
        first, firstcpu = time.perf_counter() - t0, time.process_time() - c0
    o = m.GetClientSideObject().GetOutputDataObject(0)
    nt, npts = o.GetNumberOfCells(), o.GetNumberOfPoints()
    Delete(m); del o
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
# The filter's own VTK object re-executed (Modified + Update), as the anchor
# is timed: no proxy machinery. Every run writes fresh output arrays (the old
# output is released only after the new one is made), so these are cold too.
m = MarchingCubesIsosurface(Input=tp, ContourValues=[iso], ComputeNormals=1, ComputeScalars=0)
m.UpdatePipeline()
alg = m.GetClientSideObject()
obest = obestcpu = 1e30
for r in range(repeat):
    alg.Modified()
    c0 = time.process_time(); t0 = time.perf_counter(); alg.Update()
    obest = min(obest, time.perf_counter() - t0); obestcpu = min(obestcpu, time.process_time() - c0)
    if r == 0:
        ofirst, ofirstcpu = time.perf_counter() - t0, time.process_time() - c0
Delete(m); del alg
# ParaView's floor: a new proxy of a trivial filter (PassArrays), same timing.
fbest = fbestcpu = 1e30
for r in range(repeat):
    f = PassArrays(Input=tp)
    c0 = time.process_time(); t0 = time.perf_counter(); f.UpdatePipeline()
    fbest = min(fbest, time.perf_counter() - t0); fbestcpu = min(fbestcpu, time.process_time() - c0)
    if r == 0:
        ffirst, ffirstcpu = time.perf_counter() - t0, time.process_time() - c0
    Delete(f)
from vtkmodules.vtkCommonCore import vtkSMPTools
print(json.dumps({"ms": best * 1e3, "cpu_ms": bestcpu * 1e3, "first_ms": first * 1e3, "first_cpu_ms": firstcpu * 1e3, "points": npts, "triangles": nt,
                  "peak_rss_kib": peak, "loaded_rss_kib": loaded,
                  "backend": vtkSMPTools.GetBackend(),
                  "object": {"ms": obest * 1e3, "cpu_ms": obestcpu * 1e3, "first_ms": ofirst * 1e3, "first_cpu_ms": ofirstcpu * 1e3},
                  "floor": {"ms": fbest * 1e3, "cpu_ms": fbestcpu * 1e3, "first_ms": ffirst * 1e3, "first_cpu_ms": ffirstcpu * 1e3}}))
"""


def run_json(cmd, env=None):
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1800)
    for line in reversed(r.stdout.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    raise RuntimeError("no result from %s:\n%s\n%s" % (" ".join(cmd), r.stdout[-2000:], r.stderr[-2000:]))


def read_cube(path):
    import numpy as np
    with open(path) as fh:
        lines = fh.readlines()
    natoms = abs(int(lines[2].split()[0]))
    dims = [int(lines[3 + i].split()[0]) for i in range(3)]
    vals = np.array(" ".join(lines[6 + natoms:]).split(), dtype=np.float64)
    # Cube order: x slowest, z fastest -> x fastest for a VTK image.
    return vals.reshape(dims).transpose(2, 1, 0).astype(np.float32), dims


def sines(n):
    import numpy as np
    x = np.linspace(0, 1, n, dtype=np.float64)
    a = 12 * np.pi
    return (np.sin(a * x)[None, None, :] + np.sin(1.1 * a * x)[None, :, None] +
            np.sin(0.9 * a * x)[:, None, None]).astype(np.float32)


def generate(tmp, quick):
    datasets = []
    for n in ([256] if quick else [256, 512]):
        f = sines(n)
        path = os.path.join(tmp, "sines%d.raw" % n)
        f.tofile(path)
        datasets.append(("sines%d" % n, path, (n, n, n), 0.3, 2 if n >= 512 else 3))
        del f
    g, gd = read_cube(os.path.join(ROOT, "Testing", "Data", "glycine_density.cube"))
    path = os.path.join(tmp, "glycine.raw")
    g.tofile(path)
    datasets.append(("glycine", path, tuple(gd), 0.05, 20))
    print(json.dumps(datasets))


def main():
    build = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
    quick = "--quick" in sys.argv
    core = os.path.join(build, "bin", "isosurface_core_bench")
    plugin = os.path.join(build, "lib", "paraview-5.11", "plugins", "SortLast", "SortLast.so")
    if not os.path.exists(core):
        sys.exit("no %s: build the project first (cmake --build %s)" % (core, build))
    tmp = os.path.join(build, "Testing", "Temporary", "isosurface_bench")
    os.makedirs(tmp, exist_ok=True)
    pvscript = os.path.join(tmp, "pv_run.py")
    with open(pvscript, "w") as fh:
        fh.write(PV_SCRIPT)

    # The fields are made in a child process: a child forked from a big parent
    # would start with the parent's peak RSS.
    gen = subprocess.run([sys.executable, os.path.abspath(__file__), "--gen", tmp] + (["--quick"] if quick else []),
                         capture_output=True, text=True, check=True)
    datasets = [tuple(d) for d in json.loads(gen.stdout.strip().splitlines()[-1])]

    results = []
    load0 = list(os.getloadavg())

    def add(label, r, name, dims, iso, threads):
        nvox = (dims[0] - 1) * (dims[1] - 1) * (dims[2] - 1)
        r.update({"dataset": name, "dims": list(dims), "iso": iso, "filter": label, "threads": threads,
                  "mtri_per_s": r["triangles"] / r["ms"] / 1e3, "mvox_per_s": nvox / r["ms"] / 1e3,
                  "peak_mib": r["peak_rss_kib"] / 1024.0,
                  "above_input_mib": (r["peak_rss_kib"] - r["loaded_rss_kib"]) / 1024.0})
        results.append(r)
        print("%-10s t%d %-44s %9.2f ms (cpu %8.2f) %8.2f Mtri/s %8.1f Mvox/s %8d tri  peak %7.1f MiB (+%.1f)" % (
            name, threads, label, r["ms"], r["cpu_ms"], r["mtri_per_s"], r["mvox_per_s"], r["triangles"],
            r["peak_mib"], r["above_input_mib"]), flush=True)
    for name, path, dims, iso, rep in datasets:
        dims = tuple(dims)
        for threads in (1, 2):
            runs = [("sortlast core", [core, path] + [str(d) for d in dims] + [str(iso), str(threads), "1", str(rep)],
                     None)]
            if os.path.exists(plugin):
                env = dict(os.environ, SORTLAST_PLUGIN=plugin,
                           VTK_SMP_BACKEND_IN_USE="STDThread" if threads > 1 else "Sequential",
                           VTK_SMP_MAX_THREADS=str(threads))
                runs.append(("sortlast filter (pvpython)",
                             ["pvpython", "--force-offscreen-rendering", pvscript, path] + [str(d) for d in dims] +
                             [str(iso), str(rep)], env))
            for flt in ("vtkFlyingEdges3D", "vtkSynchronizedTemplates3D", "vtkMarchingCubes"):
                if flt == "vtkMarchingCubes" and (threads > 1 or dims[0] >= 512):
                    continue  # serial only, and ~8 s a run at 512^3
                runs.append((flt, [sys.executable, os.path.abspath(__file__), "--vtk-run", flt, path] +
                             [str(d) for d in dims] + [str(iso), str(threads), str(rep)], None))
            for label, cmd, env in runs:
                try:
                    r = run_json(cmd, env)
                except Exception as e:  # keep going: report what failed
                    print("FAILED %s %s t%d: %s" % (label, name, threads, e), file=sys.stderr)
                    continue
                extra = []
                for key, sub in (("object", "sortlast filter (VTK Update in pvpython)"),
                                 ("floor", "ParaView floor: PassArrays proxy (pvpython)")):
                    if key in r:
                        x = dict(r.pop(key))
                        x.update({"points": r["points"] if key == "object" else 0,
                                  "triangles": r["triangles"] if key == "object" else 0,
                                  "peak_rss_kib": r["peak_rss_kib"], "loaded_rss_kib": r["loaded_rss_kib"],
                                  "same_process_as": label})
                        extra.append((sub, x))
                for lab, x in [(label, r)] + extra:
                    add(lab, x, name, dims, iso, threads)


    # Ratios vs vtkFlyingEdges3D at the same dataset and thread count.
    fe = {(r["dataset"], r["threads"]): r for r in results if r["filter"] == "vtkFlyingEdges3D"}
    for r in results:
        ref = fe.get((r["dataset"], r["threads"]))
        r["speed_vs_flyingedges"] = ref["ms"] / r["ms"] if ref else None
        r["cpu_speed_vs_flyingedges"] = ref["cpu_ms"] / r["cpu_ms"] if ref else None
        r["first_cpu_speed_vs_flyingedges"] = ref["first_cpu_ms"] / r["first_cpu_ms"] if ref else None
    os.makedirs(os.path.join(HERE, "results"), exist_ok=True)
    meta = {"command": "Benchmarks/isosurface_benchmark.sh %s" % build, "date": time.strftime("%Y-%m-%d %H:%M:%S"),
            "machine": os.uname().nodename, "cpus": os.cpu_count(), "normals": True,
            "load_average_start": load0, "load_average_end": list(os.getloadavg()),
            "note": "best of REPEAT runs per process; peak = max RSS of that process; above_input = peak - RSS "
                    "after the input volume was loaded (output + scratch + library overhead)"}
    with open(os.path.join(HERE, "results", "isosurface.json"), "w") as fh:
        json.dump({"meta": meta, "results": results}, fh, indent=1)
    with open(os.path.join(HERE, "results", "isosurface.md"), "w") as fh:
        fh.write("# Isosurface benchmark\n\n`%s`, %s, %d CPUs, load average %.1f at start, %.1f at end "
                 "(other jobs share the machine: wall times are noisy; CPU time of the process is the steadier "
                 "single-thread measure). Normals on, scalars off. Best of several runs, one process per row "
                 "(peak RSS is that process's).\n\n" % (meta["command"], meta["date"], meta["cpus"], load0[0],
                                                         meta["load_average_end"][0]))
        fh.write("| data | threads | filter | wall ms | CPU ms | first run CPU ms | Mtri/s (wall) | Mvoxel/s (wall) | triangles | "
                 "x FlyingEdges (wall) | x FlyingEdges (CPU) | peak MiB | above input MiB | zero-area tris | "
                 "edges not in 2 tris |\n")
        fh.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
        for r in results:
            closed = r.get("edges_not_shared_by_two")
            if closed is None and "boundary_edges" in r:
                closed = "%d (directed: boundary %d, non-manifold %d)" % (
                    r["boundary_edges"] + r["nonmanifold_edges"], r["boundary_edges"], r["nonmanifold_edges"])
            fh.write("| %s | %d | %s | %.1f | %.1f | %.1f | %.2f | %.1f | %d | %s | %s | %.1f | %.1f | %s | %s |\n" % (
                r["dataset"], r["threads"], r["filter"], r["ms"], r["cpu_ms"], r["first_cpu_ms"], r["mtri_per_s"], r["mvox_per_s"],
                r["triangles"], "%.2f" % r["speed_vs_flyingedges"] if r["speed_vs_flyingedges"] else "-",
                "%.2f" % r["cpu_speed_vs_flyingedges"] if r["cpu_speed_vs_flyingedges"] else "-", r["peak_mib"],
                r["above_input_mib"], r.get("zero_area_triangles", "-"), "-" if closed is None else closed))
        fh.write("\n## Ours / vtkFlyingEdges3D (time ratio, below 1 = ours faster; wall, CPU in brackets)\n\n"
                 "Every run is cold: fresh output memory each time (the first run of a process also pays "
                 "library and table set-up: `first run CPU ms`). `VTK Update` = the filter's VTK object "
                 "re-executed in pvpython (Debian's -O0 VTK pipeline around our -O3 code), timed like the "
                 "anchor; `proxy` = a new ParaView proxy + UpdatePipeline each run, which includes "
                 "ParaView's own per-proxy cost, shown by the `floor` row (a trivial PassArrays proxy).\n\n"
                 "| data | threads | core | filter, VTK Update | filter, proxy | proxy minus floor |\n|---|---|---|---|---|---|\n")
        byk = {}
        for r in results:
            byk.setdefault((r["dataset"], r["threads"]), {})[r["filter"]] = r
        for (ds, th), m in byk.items():
            ref = m.get("vtkFlyingEdges3D")
            if not ref:
                continue
            def ratio(f):
                x = m.get(f)
                return "%.2f (%.2f)" % (x["ms"] / ref["ms"], x["cpu_ms"] / ref["cpu_ms"]) if x else "-"
            fl, px = m.get("ParaView floor: PassArrays proxy (pvpython)"), m.get("sortlast filter (pvpython)")
            net = "%.2f (%.2f)" % ((px["ms"] - fl["ms"]) / ref["ms"], (px["cpu_ms"] - fl["cpu_ms"]) / ref["cpu_ms"]) \
                if fl and px else "-"
            fh.write("| %s | %d | %s | %s | %s | %s |\n" % (ds, th, ratio("sortlast core"),
                     ratio("sortlast filter (VTK Update in pvpython)"), ratio("sortlast filter (pvpython)"), net))
        fh.write("\nOur core's count is of directed edges without their reverse (open ends at the volume's "
                 "border count too: the sines surfaces leave the box); VTK's column counts undirected edges "
                 "not shared by exactly two triangles.\n")
    print("wrote %s" % os.path.join(HERE, "results", "isosurface.{md,json}"))


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--vtk-run":
        vtk_run(sys.argv[2:])
    elif len(sys.argv) > 1 and sys.argv[1] == "--gen":
        generate(sys.argv[2], "--quick" in sys.argv)
    else:
        main()
