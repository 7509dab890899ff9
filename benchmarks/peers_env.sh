#!/usr/bin/env bash
# The Python peers' environment for benchmarks/peers.py and benchmarks/bench_peers.py: a
# virtual environment beside the repository (../peervenv, or $1) that sees this Python's
# packages (PyVista and VTK come with the test extra's machine; installed here when missing)
# and adds Panda3D. Panda3D's AO filter needs an X server (Xvfb, started by the scripts):
#   apt-get install -y xvfb xauth
# Open3D is not installed: its Filament renderer needs Vulkan (lavapipe) and libusb here, and
# exposes AO only as on/off (docs/peers.md).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${1:-$here/../../peervenv}"
python3 -m venv --system-site-packages "$venv"
"$venv/bin/python" -m pip install --quiet "panda3d==1.10.16"
"$venv/bin/python" -c "import pyvista, vtk" 2>/dev/null \
    || "$venv/bin/python" -m pip install --quiet "pyvista==0.49.3" "vtk==9.7.2"
"$venv/bin/python" -c "import panda3d, pyvista, vtk; print('peers:', panda3d.__version__, pyvista.__version__, vtk.vtkVersion.GetVTKVersion())"
