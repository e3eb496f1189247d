#!/usr/bin/env bash
# pvb.sh NP TIMEOUT args...: Benchmarks/report/suite_frame.py in pvbatch on NP
# MPI ranks (oversubscribed when NP > cores) under a private Xvfb, through
# Testing/Scripts/sortlast_run.py. Needs SORTLAST_PLUGIN and PYTHONPATH set.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
np="$1"; t="$2"; shift 2
exec python3 "$here/../../Testing/Scripts/sortlast_run.py" --xvfb --mpi "$np" --timeout "$t" -- \
  pvbatch --force-offscreen-rendering "$here/suite_frame.py" "$@"
