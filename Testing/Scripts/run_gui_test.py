#!/usr/bin/env python3
"""Run a Qt-client script test: the client's exit code does not report script
errors, so the script writes a marker file when its checks pass.

    run_gui_test.py -- paraview --script=S.py --exit
    run_gui_test.py -- paraview --server-url=cs://localhost:{port} --script=S.py --exit
Sets SORTLAST_GUI_MARKER for the script; exits 0 only if the marker appeared.
"{port}" in an argument becomes $SORTLAST_SERVER_PORT (the pvserver that
sortlast_run.py --pvserver started).
"""
import os
import subprocess
import sys
import tempfile

cmd = sys.argv[1:]
if cmd and cmd[0] == "--":
    cmd = cmd[1:]
port = os.environ.get("SORTLAST_SERVER_PORT", "")
cmd = [c.replace("{port}", port) for c in cmd]
marker = os.path.join(tempfile.mkdtemp(prefix="sortlast-gui-"), "passed")
env = dict(os.environ, SORTLAST_GUI_MARKER=marker)
rc = subprocess.call(cmd, env=env)
if not os.path.exists(marker):
    sys.stderr.write("GUI test: the script did not report success (client exit code %d)\n" % rc)
    sys.exit(1)
print("GUI test: passed (client exit code %d)" % rc)
