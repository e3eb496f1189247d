"""Run one benchmark step, record how it went.

    python3 step.py STEPS.jsonl NAME TIMEOUT_S LOG -- CMD ...

Runs CMD in its own session with stdout+stderr to LOG; after TIMEOUT_S sends
SIGINT to the step's process group (sortlast_run.py then stops the Xvfb and
mpirun it started), SIGKILL 15 s later. Appends one JSON line to STEPS.jsonl:
name, command, rc (124 = timed out), seconds, 1-minute load average before
and after, UTC start and end. Exit status: the step's.
"""
import json
import os
import signal
import subprocess
import sys
import time


def load():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def main():
    steps, name, timeout, log = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
    cmd = sys.argv[6:] if sys.argv[5] == "--" else sys.argv[5:]
    l0, t0, start = load(), time.time(), time.strftime("%H:%M:%S", time.gmtime())
    sys.stderr.write("== [%s UTC] %s (load %.1f)\n" % (start, name, l0))
    sys.stderr.flush()
    with open(log, "w") as out:
        p = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            rc = p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            for sig, wait in ((signal.SIGINT, 15), (signal.SIGKILL, 5)):
                try:
                    os.killpg(p.pid, sig)
                except ProcessLookupError:
                    break
                try:
                    p.wait(timeout=wait)
                    break
                except subprocess.TimeoutExpired:
                    pass
            rc = 124
    rec = {"name": name, "command": " ".join(cmd), "rc": rc, "seconds": time.time() - t0,
           "load_before": l0, "load_after": load(), "start_utc": start,
           "end_utc": time.strftime("%H:%M:%S", time.gmtime()), "log": log}
    with open(steps, "a") as f:
        f.write(json.dumps(rec) + "\n")
    sys.stderr.write("   %s: rc %d, %.0f s\n" % (name, rc, rec["seconds"]))
    return rc


if __name__ == "__main__":
    sys.exit(main())
