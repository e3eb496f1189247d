"""Shared helpers for SortLast's Python tests (pvbatch and pvpython).

    from sortlast_testing import load_plugin, temp_path, rank_info, compare_images

load_plugin() loads SortLast.so from $SORTLAST_PLUGIN on the client and, when
connected, on the server. Tests fail by raising (pvbatch exits non-zero on an
uncaught exception; `fail()` makes that explicit on every rank).
"""
import os
import sys


def load_plugin(ns=None):
    from paraview import simple, servermanager
    path = os.environ.get("SORTLAST_PLUGIN")
    if not path or not os.path.exists(path):
        fail("SORTLAST_PLUGIN does not name the built plugin: %r" % path)
    simple.LoadPlugin(path, remote=False, ns=ns)
    if servermanager.ActiveConnection and servermanager.ActiveConnection.IsRemote():
        simple.LoadPlugin(path, remote=True, ns=ns)


def rank_info():
    """(rank, size) of this process among the pvbatch / pvserver ranks."""
    from paraview import servermanager
    pm = servermanager.vtkProcessModule.GetProcessModule()
    return pm.GetPartitionId(), pm.GetNumberOfLocalPartitions()


def finish_frame(view):
    """Wait until the view's last frame is in its framebuffer: reads one
    depth pixel back, which waits for any deferred OpenGL work (llvmpipe draws at
    the next flush). Benchmarks time Render() + this for every view, so a view
    that presents its window and one that does not are timed to the same
    point: the image readable."""
    return view.GetRenderWindow().GetZbufferDataAtPoint(0, 0)


def data_path(name):
    return os.path.join(os.environ["SORTLAST_DATA_DIR"], name)


def baseline_path(name):
    return os.path.join(os.environ["SORTLAST_BASELINE_DIR"], name)


def temp_path(name):
    d = os.environ.get("SORTLAST_TEMP_DIR", "/tmp")
    os.makedirs(d, exist_ok=True)
    return os.path.join(d, name)


def fail(msg):
    sys.stderr.write("FAILED: %s\n" % msg)
    sys.stderr.flush()
    os._exit(1)  # also on non-root ranks, so mpirun reports the failure


def check(cond, msg):
    if not cond:
        fail(msg)


def read_png(path):
    """RGB(A) numpy array of a PNG, rows top first."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    a = vtk_to_numpy(img.GetPointData().GetScalars())
    return a.reshape(h, w, -1)[::-1]


def image_difference(a, b):
    """Per-pixel max-over-channels absolute difference: (mean, p99, max)."""
    import numpy
    if a.shape[:2] != b.shape[:2]:
        return (float("inf"),) * 3
    c = min(a.shape[2], b.shape[2], 3)
    d = numpy.abs(a[..., :c].astype(numpy.int32) - b[..., :c].astype(numpy.int32)).max(axis=2)
    return float(d.mean()), float(numpy.percentile(d, 99)), float(d.max())
