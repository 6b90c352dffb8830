#!/usr/bin/env bash
# Create the project-local environment (.venv) and build the colcon workspace.
#
#   tools/bootstrap.sh            # what `make build` runs
#
# Idempotent: the venv is updated only when tools/requirements.lock changes, and colcon
# rebuilds only what changed. Writes nothing outside the repository (pip's cache is
# .cache/pip).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
venv="$root/.venv"
stamps="$root/.stamps"
mkdir -p "$stamps"
# Everything the build writes stays in the repository: pip's cache too.
export PIP_CACHE_DIR="$root/.cache/pip"

pick_python() {
  for py in "${RABBIT_PYTHON:-}" python3.12 python3.11 python3.13 python3.10 python3; do
    [ -n "$py" ] || continue
    command -v "$py" >/dev/null 2>&1 || continue
    if "$py" -c 'import sys; sys.exit(0 if (3,10) <= sys.version_info[:2] <= (3,13) else 1)' 2>/dev/null; then
      echo "$py"; return 0
    fi
  done
  echo "bootstrap: no Python 3.10-3.13 found (the ROS 2 Jazzy wheels exist only for those); set RABBIT_PYTHON" >&2
  return 1
}

lock_hash=$(sha256sum tools/requirements.lock tools/bootstrap.sh | sha256sum | cut -c1-16)
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamps/venv" 2>/dev/null)" != "$lock_hash" ]; then
  if [ ! -x "$venv/bin/python" ]; then
    py=$(pick_python)
    echo "bootstrap: creating $venv with $($py --version)"
    "$py" -m venv "$venv"
  else
    echo "bootstrap: tools/requirements.lock changed; updating $venv"
  fi
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade "pip<27"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r tools/requirements.lock
  # docs/ENVIRONMENT.md: the wheels' exported CMake targets carry include paths of the machine
  # they were built on (/opt/python/cp3XX-cp3XX/...). Point them at this interpreter's
  # include directory and numpy's. Only files inside the venv are touched.
  "$venv/bin/python" - "$venv" <<'PY'
import pathlib, re, sys, sysconfig
import numpy
venv = pathlib.Path(sys.argv[1])
inc = sysconfig.get_paths()["include"]
npinc = numpy.get_include()
pat_np = re.compile(r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/_core/include")
pat_py = re.compile(r"/opt/python/cp3\d+-cp3\d+/include/python3\.\d+")
n = 0
for f in venv.glob("share/*/cmake/*rosidl_generator_pyExport.cmake"):
    text = f.read_text()
    new = pat_py.sub(inc, pat_np.sub(npinc, text))
    if new != text:
        f.write_text(new); n += 1
print(f"bootstrap: fixed include paths in {n} exported CMake files")
PY
  echo "$lock_hash" > "$stamps/venv"
fi

# The ROS wheels' environment (LD_LIBRARY_PATH etc.) comes from env.sh.
# shellcheck disable=SC1091
. "$root/env.sh" --no-overlay
cd "$root/rabbit_ws"
colcon --log-base log build --symlink-install --base-paths src \
  --event-handlers console_cohesion- status- summary+ \
  --cmake-args -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF -Wno-dev 2>&1 | \
  grep -v "^\$" || { echo "bootstrap: colcon build failed (log: rabbit_ws/log/latest_build)" >&2; exit 1; }
test -f "$root/rabbit_ws/install/setup.bash"
