#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder's image
# (Ubuntu 22.04 or newer: the grader needs Python 3.10 or newer). It puts
# the grader's pip packages in a virtual environment of their own, which
# run_autograder then uses, so no system Python is changed (Ubuntu 24.04
# refuses pip installs into it).
#
# AUTOGRADER_ROOT (default /autograder) and AUTOGRADER_VENV (default
# /opt/mapping-autograder) move what it uses, to try it on another machine.
set -euo pipefail

ROOT="${AUTOGRADER_ROOT:-/autograder}"
SOURCE="$ROOT/source"
VENV="${AUTOGRADER_VENV:-/opt/mapping-autograder}"

export DEBIAN_FRONTEND=noninteractive
apt-get update
# bubblewrap is the jail each run goes in (where the container allows user
# namespaces; otherwise the grader runs each submission as a dedicated uid
# and says so).
apt-get install -y --no-install-recommends python3 python3-venv python3-pip bubblewrap ca-certificates

python3 - <<'PYTHON'
import sys
if sys.version_info < (3, 10):
    sys.exit(
        f"setup.sh: the grader needs Python 3.10 or newer and this image has {sys.version.split()[0]}; "
        "choose the Ubuntu 22.04 (or newer) base image in the autograder settings"
    )
PYTHON

# requirements.txt pins numpy and Pillow to the versions CI tests (the kit's
# constraints.txt): one line for Python 3.10 (Ubuntu 22.04), one for newer.
python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install --no-cache-dir --upgrade pip
"$VENV/bin/python" -m pip install --no-cache-dir -r "$SOURCE/requirements.txt"

# The grader's tree and the cases are readable by root only: where the
# container refuses bubblewrap its namespaces, permissions are what keeps
# a submission (run as a dedicated unprivileged uid) from reading them,
# and the grader refuses to start while any of them is readable.
chmod -R go-rwx "$SOURCE"

# Fail the image build now, not the first submission, if something is missing.
cd "$SOURCE"
"$VENV/bin/python" -c "import mapkit.gradescope.autograde, mapkit.grader.sandbox.child; print('setup.sh: the grader imports')"
