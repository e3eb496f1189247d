"""Frame measurements for the benchmark report (Benchmarks/run_all.sh).

    pvbatch --force-offscreen-rendering suite_frame.py --mode MODE --json OUT [options]

Modes (each writes one JSON object to --json, on rank 0):
  scaling  the ~500k-triangle molecular scene (SortLastDemoScene, 2232 atoms,
           224-triangle glyph spheres) in a SortLastRenderView with 1 rasterizer
           thread per rank; per frame: wall time of Render() on rank 0, the
           view's FrameStatistics (per-rank raster_ms, composite_ms, bytes,
           messages) and the CPU time of every rank's process (read from
           /proc by rank 0: pvbatch runs the script on rank 0 only).
           --rank-images DIR: one more frame with RankImageDirectory=DIR.
  piece    np=1 only: for r in 0..P-1, the atoms of piece r of P (the slab a
           rank r of P would hold, from the demo scene's own UpdatePiece), in
           the whole scene's camera, rasterized alone with 1 thread: the
           uncontended raster time a rank would have with a core of its own.
  trade    the accuracy-speed knobs against a high-accuracy reference image
           (MolecularSpheres level --ref-level, Phong, full size).
  growth   frame time against triangle count (MolecularSpheres levels /
           atom counts) and against image size.
"""
import argparse
import json
import os
import time

from paraview.simple import *
import sortlast_testing as slt

ap = argparse.ArgumentParser()
ap.add_argument("--mode", required=True)
ap.add_argument("--json", required=True)
ap.add_argument("--frames", type=int, default=7)
ap.add_argument("--size", type=int, default=1024)
ap.add_argument("--atoms", type=int, default=2232)
ap.add_argument("--pieces", type=int, default=1)
ap.add_argument("--threads", type=int, default=1)
ap.add_argument("--rank-images", default="")
ap.add_argument("--ref-level", type=int, default=4)
ap.add_argument("--max-triangles", type=float, default=1e7)
ap.add_argument("--max-size", type=int, default=4096)
ap.add_argument("--tmp", default="/tmp")
a = ap.parse_args()
os.makedirs(a.tmp, exist_ok=True)
slt.load_plugin(globals())
rank, ranks = slt.rank_info()


# ---------------------------------------------------------------- scenes
def glyph_scene(atoms):
    """The platform.md anchor: 224-triangle UV spheres (theta 16, phi 9)."""
    scene = SortLastDemoScene(NumberOfAtoms=atoms)
    src = Glyph(Input=scene, GlyphType="Sphere", ScaleArray=["POINTS", "radius"],
                ScaleFactor=2.0, GlyphMode="All Points")
    src.GlyphType.ThetaResolution = 16
    src.GlyphType.PhiResolution = 9
    return scene, src


def sphere_scene(atoms, level):
    scene = SortLastDemoScene(NumberOfAtoms=atoms)
    src = MolecularSpheres(Input=scene, TessellationMode="Fixed Level", Level=level)
    return scene, src


def triangles_of(src):
    src.UpdatePipeline()
    return int(src.GetDataInformation().GetNumberOfCells())


def make_view(size, stock=False, threads=1, shading="Gouraud", sparse=1):
    view = CreateView("RenderView" if stock else "SortLastRenderView")
    view.ViewSize = [size, size]
    view.OrientationAxesVisibility = 0
    if not stock:
        view.RasterizerThreads = threads
        view.Shading = shading
        view.SparseCompositing = sparse
    return view


def show(src, view):
    rep = Show(src, view)
    if "atom_type" in src.PointData.keys():
        ColorBy(rep, ("POINTS", "atom_type"))
        rep.RescaleTransferFunctionToDataRange(True, False)
    return rep


def set_camera(view, cam):
    c = view.GetActiveCamera()
    c.SetPosition(cam["position"])
    c.SetFocalPoint(cam["focal"])
    c.SetViewUp(cam["up"])
    c.SetViewAngle(cam["angle"])
    view.CenterOfRotation = cam["focal"]


def get_camera(view):
    c = view.GetActiveCamera()
    return {"position": list(c.GetPosition()), "focal": list(c.GetFocalPoint()),
            "up": list(c.GetViewUp()), "angle": c.GetViewAngle()}


def stats_of(view):
    view.UpdatePropertyInformation()
    return json.loads(view.GetProperty("FrameStatistics").GetData())


# ----------------------------------------------------- per-rank CPU time
def rank_pids():
    """pid of every rank of this mpirun on this host (siblings of this process)."""
    me = os.getpid()
    ppid = os.getppid()
    pids = {}
    for p in os.listdir("/proc"):
        if not p.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % p) as f:
                st = f.read()
            if int(st[st.rindex(")") + 2:].split()[1]) != ppid and int(p) != me:
                continue
            with open("/proc/%s/environ" % p, "rb") as f:
                env = dict(kv.split(b"=", 1) for kv in f.read().split(b"\0") if b"=" in kv)
            r = env.get(b"OMPI_COMM_WORLD_RANK")
            if r is not None:
                pids[int(r)] = int(p)
        except (OSError, ValueError):
            pass
    if not pids:
        pids[0] = me
    return [pids.get(r) for r in range(max(pids) + 1)]


def cpu_seconds(pids):
    tick = os.sysconf("SC_CLK_TCK")
    out = []
    for p in pids:
        try:
            with open("/proc/%d/stat" % p) as f:
                st = f.read()
            fields = st[st.rindex(")") + 2:].split()
            out.append((int(fields[11]) + int(fields[12])) / tick)
        except (OSError, TypeError):
            out.append(float("nan"))
    return out


def timed_frames(view, frames, pids=None):
    """Render `frames` frames (camera nudged +-0.5 degree so each is a new frame)."""
    cam = view.GetActiveCamera()
    walls, stats, cpus = [], [], []
    for i in range(frames):
        cam.Azimuth(0.5 if i % 2 == 0 else -0.5)
        c0 = cpu_seconds(pids) if pids else None
        t0 = time.perf_counter()
        Render(view)
        slt.finish_frame(view)  # both views timed until the image is readable
        walls.append(1000.0 * (time.perf_counter() - t0))
        if pids:
            c1 = cpu_seconds(pids)
            cpus.append([1000.0 * (y - x) for x, y in zip(c0, c1)])
        if view.GetXMLName() == "SortLastRenderView":
            stats.append(stats_of(view))
    return walls, stats, cpus


def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def write(obj):
    if rank == 0:
        with open(a.json, "w") as f:
            json.dump(obj, f, indent=1)


# ---------------------------------------------------------------- modes
def mode_scaling():
    scene, src = glyph_scene(a.atoms)
    tris = triangles_of(src)
    view = make_view(a.size, threads=a.threads)
    show(src, view)
    ResetCamera(view)
    Render(view)  # geometry conversion, not timed
    Render(view)
    pids = rank_pids()
    walls, stats, cpus = timed_frames(view, a.frames, pids)
    out = {"mode": "scaling", "ranks": ranks, "triangles": tris, "size": a.size,
           "threads_per_rank": a.threads, "frames": a.frames, "wall_ms": walls,
           "stats": stats, "cpu_ms": cpus, "pids_found": sum(p is not None for p in pids),
           "camera": get_camera(view)}
    if a.rank_images:
        os.makedirs(a.rank_images, exist_ok=True)
        view.RankImageDirectory = a.rank_images
        Render(view)
        view.RankImageDirectory = ""
        SaveScreenshot(os.path.join(a.rank_images, "screenshot.png"), view)
    write(out)


def mode_piece():
    """Each piece of P alone on one process, one thread, the whole scene's camera."""
    if ranks != 1:
        slt.fail("piece mode runs on one rank")
    scene, src = glyph_scene(a.atoms)
    view = make_view(a.size, threads=1)
    rep = show(src, view)
    ResetCamera(view)
    Render(view)
    cam = get_camera(view)
    Hide(src, view)
    algo = scene.GetClientSideObject()
    from vtkmodules.vtkCommonDataModel import vtkPolyData
    rows = []
    for r in range(a.pieces):
        algo.UpdatePiece(r, a.pieces, 0)
        pd = vtkPolyData()
        pd.DeepCopy(algo.GetOutputDataObject(0))
        tp = TrivialProducer()
        tp.GetClientSideObject().SetOutput(pd)
        g = Glyph(Input=tp, GlyphType="Sphere", ScaleArray=["POINTS", "radius"],
                  ScaleFactor=2.0, GlyphMode="All Points")
        g.GlyphType.ThetaResolution = 16
        g.GlyphType.PhiResolution = 9
        tris = triangles_of(g)
        show(g, view)
        set_camera(view, cam)
        Render(view)
        Render(view)
        walls, stats, _ = timed_frames(view, a.frames)
        rows.append({"piece": r, "atoms": pd.GetNumberOfPoints(), "triangles": tris,
                     "raster_ms": [s["raster_ms"][0] for s in stats], "wall_ms": walls})
        Hide(g, view)
        Delete(g)
        Delete(tp)
    write({"mode": "piece", "pieces": a.pieces, "size": a.size, "frames": a.frames, "rows": rows})


def screenshot(view, name):
    path = os.path.join(a.tmp, name)
    SaveScreenshot(path, view, ImageResolution=[a.size, a.size])
    return path


def upscale(img, f):
    import numpy
    return numpy.repeat(numpy.repeat(img, f, axis=0), f, axis=1)


def mode_trade():
    """All settings' views alive at once, frames interleaved round-robin, so a
    burst of load from other jobs hits every setting alike."""
    cache = {}

    def scene_for(level):
        if level not in cache:
            cache[level] = sphere_scene(a.atoms, level)
        return cache[level]

    def make(label, knob, level, shading="Gouraud", sparse=1, reduction=1, stock=False):
        scene, src = scene_for(level)
        size = a.size // reduction
        view = make_view(size, stock=stock, threads=a.threads, shading=shading, sparse=sparse)
        show(src, view)
        return {"label": label, "knob": knob, "level": level, "shading": shading,
                "sparse": sparse, "reduction": reduction, "stock": stock,
                "triangles": triangles_of(src), "view": view, "size": size,
                "walls": [], "stats": []}

    def image_of(c):
        set_camera(c["view"], cam)
        path = os.path.join(a.tmp, "trade_%s.png" % c["label"].replace(" ", "_").replace("/", "_"))
        SaveScreenshot(path, c["view"], ImageResolution=[c["size"], c["size"]])
        img = slt.read_png(path)[..., :3]
        if c["reduction"] > 1:
            img = upscale(img, c["reduction"])
        return path, img

    def finish(c):
        row = {k: v for k, v in c.items() if k not in ("view", "walls", "stats")}
        row.update({"frame_ms": median(c["walls"]), "frame_ms_min": min(c["walls"]),
                    "wall_ms": c["walls"]})
        if c["stats"]:
            row["raster_ms"] = median([max(s["raster_ms"]) for s in c["stats"]])
            row["composite_ms"] = median([max(s["composite_ms"]) for s in c["stats"]])
            row["bytes_sent_max"] = max(c["stats"][-1]["bytes_sent"])
        return row

    def frames_of(configs, frames):
        for c in configs:
            set_camera(c["view"], cam)
            Render(c["view"])  # conversion / upload, not timed
        for i in range(frames):
            for c in configs:
                w, st, _ = timed_frames(c["view"], 1)
                c["walls"] += w
                c["stats"] += st

    # the reference first (alone: the finest level is the biggest geometry), then freed
    ref_c = make("reference", "reference", a.ref_level, shading="Phong")
    ResetCamera(ref_c["view"])
    cam = get_camera(ref_c["view"])
    frames_of([ref_c], 3)
    ref_path, ref = image_of(ref_c)
    ref_row = finish(ref_c)
    ref_row["image"] = ref_path
    ref_row.update(zip(("err_mean", "err_p99", "err_max"), slt.image_difference(ref, ref)))
    Delete(ref_c["view"])
    Delete(cache.pop(a.ref_level)[1])

    base = 2
    configs = [make("level %d" % lv, "sphere level", lv) for lv in range(0, a.ref_level)
               if lv != base]
    configs += [make("shading %s" % sh, "shading", base, shading=sh)
                for sh in ("Flat", "Gouraud", "Phong")]
    configs += [make("full compositing", "compositing", base, sparse=0)]
    configs += [make("reduction 1/%d" % f, "image reduction", base, reduction=f) for f in (2, 4)]
    configs += [make("stock RenderView", "anchor: VTK OpenGL (llvmpipe)", base, stock=True)]
    frames_of(configs, a.frames)
    rows = [ref_row]
    for c in configs:
        path, img = image_of(c)
        row = finish(c)
        row["image"] = path
        m, p99, mx = slt.image_difference(img, ref)
        row.update({"err_mean": m, "err_p99": p99, "err_max": mx})
        rows.append(row)
        print("trade: %-28s %8.1f ms (min %.1f)  err mean %.3f p99 %.0f max %.0f" %
              (row["label"], row["frame_ms"], row["frame_ms_min"], m, p99, mx), flush=True)
        if c["label"] == "shading Gouraud":  # the base setting is also the level-2 / sparse row
            for label, knob in (("level %d" % base, "sphere level"),
                                ("sparse compositing", "compositing")):
                rows.append(dict(row, label=label, knob=knob, same_as="shading Gouraud"))
    write({"mode": "trade", "ranks": ranks, "size": a.size, "atoms": a.atoms,
           "ref_level": a.ref_level, "threads_per_rank": a.threads, "base_level": base,
           "frames": a.frames, "interleaved": True, "rows": rows})


def mode_growth():
    rows_t, rows_s = [], []
    # triangle count: MolecularSpheres level 2 (320 triangles per atom), atoms scaled.
    targets = [1e4, 3.16e4, 1e5, 3.16e5, 1e6, 3.16e6, 1e7]
    for t in targets:
        if t > a.max_triangles * 1.01:
            rows_t.append({"target": t, "skipped": "above --max-triangles %.3g" % a.max_triangles})
            continue
        atoms = max(1, int(round(t / 320)))
        scene, src = sphere_scene(atoms, 2)
        t0 = time.perf_counter()
        tris = triangles_of(src)
        filt_ms = 1000 * (time.perf_counter() - t0)
        view = make_view(a.size, threads=a.threads)
        show(src, view)
        ResetCamera(view)
        t0 = time.perf_counter()
        Render(view)
        first_ms = 1000 * (time.perf_counter() - t0)
        frames = a.frames if t <= 1.01e6 else 3
        walls, stats, _ = timed_frames(view, frames)
        rows_t.append({"target": t, "atoms": atoms, "triangles": tris, "filter_ms": filt_ms,
                       "first_frame_ms": first_ms, "frame_ms": median(walls),
                       "frame_ms_min": min(walls),
                       "raster_ms": median([max(s["raster_ms"]) for s in stats]),
                       "composite_ms": median([max(s["composite_ms"]) for s in stats])})
        print("growth: %d triangles %.1f ms" % (tris, median(walls)), flush=True)
        Delete(view)
        Delete(src)
        Delete(scene)
    scene, src = glyph_scene(2232)
    tris = triangles_of(src)
    for size in (256, 512, 1024, 2048, 4096):
        if size > a.max_size:
            rows_s.append({"size": size, "skipped": "above --max-size %d" % a.max_size})
            continue
        view = make_view(size, threads=a.threads)
        show(src, view)
        ResetCamera(view)
        Render(view)
        walls, stats, _ = timed_frames(view, a.frames if size <= 2048 else 3)
        rows_s.append({"size": size, "triangles": tris, "frame_ms": median(walls),
                       "frame_ms_min": min(walls),
                       "raster_ms": median([max(s["raster_ms"]) for s in stats]),
                       "composite_ms": median([max(s["composite_ms"]) for s in stats])})
        print("growth: %d^2 %.1f ms" % (size, median(walls)), flush=True)
        Delete(view)
    write({"mode": "growth", "ranks": ranks, "threads_per_rank": a.threads, "size": a.size,
           "triangles_rows": rows_t, "size_rows": rows_s})


{"scaling": mode_scaling, "piece": mode_piece, "trade": mode_trade,
 "growth": mode_growth}[a.mode]()
