#!/usr/bin/env python3
"""Run one test command with the servers it needs, and leave nothing running.

    sortlast_run.py [--xvfb] [--mpi NP] [--pvserver NP] [--timeout S] -- CMD ...

--xvfb         start a private Xvfb (with -noreset: without it the server resets
               when its last client leaves and drops connections arriving then)
               and export DISPLAY to everything below.
--mpi NP       run CMD under mpirun -np NP (oversubscribed when NP > cores).
--pvserver NP  start `mpirun -np NP pvserver` on a free loopback port, wait until
               it accepts connections, and export SORTLAST_SERVER_PORT to CMD
               (a pvpython client script connects there).
--timeout S    kill everything and fail after S seconds: a deadlock is a failure,
               never a hung CI.

Every child runs in its own process group, which is killed on exit.
"""

import argparse
import os
import select
import signal
import socket
import subprocess
import sys
import tempfile
import time

MPIRUN_FLAGS = [
    "--allow-run-as-root",
    "--oversubscribe",
    "--bind-to", "none",
    # Shared memory between ranks on one host; no network interfaces needed.
    "--mca", "btl", "self,vader",
    "--mca", "btl_vader_single_copy_mechanism", "none",
]


FORWARDED = ("DISPLAY", "PYTHONPATH", "LD_LIBRARY_PATH", "LD_PRELOAD", "VTK_SMP_BACKEND_IN_USE",
             "VTK_SMP_MAX_THREADS", "LP_NUM_THREADS", "OMP_NUM_THREADS")


def mpirun_prefix(np_, env):
    """mpirun with the variables the ranks need forwarded (those set, plus SORTLAST_*)."""
    cmd = ["mpirun"] + MPIRUN_FLAGS + ["-np", str(np_)]
    for k in sorted(env):
        if k in FORWARDED or k.startswith("SORTLAST_"):
            cmd += ["-x", k]
    return cmd


class Children:
    def __init__(self):
        self.procs = []

    def start(self, cmd, **kw):
        p = subprocess.Popen(cmd, start_new_session=True, **kw)
        self.procs.append(p)
        return p

    def kill_all(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
        deadline = time.time() + 5
        for p in reversed(self.procs):
            try:
                p.wait(timeout=max(0.1, deadline - time.time()))
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait()


def start_xvfb(children):
    """Start Xvfb on a display number it picks itself (-displayfd) and return
    ":N" once it accepts connections. Xvfb takes the number under its own lock
    file, so two tests starting at once cannot end up sharing one server (with
    a number chosen here first, the loser of that race saw the winner's socket,
    went on with the winner's server and lost its X connection when the
    winner's test ended)."""
    r, w = os.pipe()
    try:
        p = children.start(["Xvfb", "-displayfd", str(w), "-screen", "0", "1920x1200x24",
                            "-nolisten", "tcp", "-noreset"], stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, pass_fds=(w,))
    finally:
        os.close(w)
    try:
        data = b""
        deadline = time.time() + 30
        while not data.endswith(b"\n") and time.time() < deadline:
            ready, _, _ = select.select([r], [], [], max(0.0, deadline - time.time()))
            if not ready:
                break
            chunk = os.read(r, 16)
            if not chunk:
                break  # Xvfb exited without a display
            data += chunk
    finally:
        os.close(r)
    if not data.strip().isdigit() or p.poll() is not None:
        raise RuntimeError("Xvfb did not start (it reported %r)" % data)
    return ":%d" % int(data)


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_pvserver(children, np_, env, timeout):
    port = free_port()
    log = tempfile.TemporaryFile(mode="w+")
    cmd = mpirun_prefix(np_, env) + ["pvserver", "--server-port=%d" % port, "--disable-registry"]
    p = children.start(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
    deadline = time.time() + timeout
    while time.time() < deadline:
        log.seek(0)
        text = log.read()
        if "Accepting connection" in text:
            return port
        if p.poll() is not None:
            sys.stderr.write(text)
            raise RuntimeError("pvserver exited with %d before accepting" % p.returncode)
        time.sleep(0.2)
    raise RuntimeError("pvserver did not accept connections within %d s" % timeout)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--xvfb", action="store_true")
    ap.add_argument("--mpi", type=int, default=0)
    ap.add_argument("--pvserver", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("cmd", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    cmd = a.cmd[1:] if a.cmd and a.cmd[0] == "--" else a.cmd
    if not cmd:
        ap.error("no command")

    env = dict(os.environ)
    children = Children()
    # Killed from outside (ctest, a user's Ctrl-C): still take the children
    # down, they run in sessions of their own.
    def stop(signum, _frame):
        raise SystemExit(128 + signum)
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    rc = 1
    try:
        if a.xvfb:
            env["DISPLAY"] = start_xvfb(children)
        if a.pvserver:
            env["SORTLAST_SERVER_PORT"] = str(start_pvserver(children, a.pvserver, env,
                                                              min(120, a.timeout)))
        if a.mpi:
            cmd = mpirun_prefix(a.mpi, env) + cmd
        p = children.start(cmd, env=env)
        try:
            rc = p.wait(timeout=a.timeout)
        except subprocess.TimeoutExpired:
            sys.stderr.write("sortlast_run: timed out after %g s: %s\n" % (a.timeout, " ".join(cmd)))
            rc = 124
    except Exception as e:  # a launcher failure is a test failure, said plainly
        sys.stderr.write("sortlast_run: %s\n" % e)
        rc = 1
    finally:
        children.kill_all()
    return rc


if __name__ == "__main__":
    sys.exit(main())
