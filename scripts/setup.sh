#!/usr/bin/env bash
# Set up the project: system tools, the .venv with the pinned ROS 2 Jazzy wheels, and the
# colcon workspace ros2_ws. Idempotent: each step runs only when its inputs changed, so a
# second run only checks and finishes in a few seconds.
set -euo pipefail

usage() {
  cat <<'EOF'
usage: bash scripts/setup.sh [--test] [--force] [-h|--help]

Prepares the project in place (run from anywhere):
  1. installs cmake, g++ and make with apt-get when missing (needs root);
  2. creates .venv with python3.11 when missing (override the interpreter with PYTHON=...);
  3. pip-installs requirements.txt (and requirements-test.txt with --test) when the files
     changed since the last successful install (stamp: .venv/.swarm-requirements.stamp);
  4. rewrites the wheels' hard-coded /opt/python/cp311-cp311 include paths in the .venv
     CMake exports to this machine's paths (idempotent);
  5. builds ros2_ws with colcon --symlink-install (with the vendored tf2_msgs only when
     .venv has no tf2_msgs) when msgs/ or a package's manifest
     (package.xml, setup.py, setup.cfg, CMakeLists.txt, resource/, top-level entries)
     changed (stamp: ros2_ws/install/.swarm-build.stamp). New Python modules need no
     rebuild thanks to --symlink-install.

options:
  --test     also install the test-only packages of requirements-test.txt
  --force    reinstall the requirements and rebuild the workspace
  -h, --help show this help

Afterwards: source scripts/env.sh  (activates .venv and sources ros2_ws/install/setup.bash)
EOF
}

with_test=0
force=0
for arg in "$@"; do
  case "$arg" in
    --test) with_test=1 ;;
    --force) force=1 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "setup.sh: unknown argument '$arg' (see --help)" >&2; exit 2 ;;
  esac
done

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
ws="$root/ros2_ws"
req="$root/requirements.txt"
req_test="$root/requirements-test.txt"
req_stamp="$venv/.swarm-requirements.stamp"
build_stamp="$ws/install/.swarm-build.stamp"

log() { echo "[setup] $*"; }
die() { echo "[setup] error: $*" >&2; exit 1; }

# Several developers (and test.sh) may run this at once in one tree: serialise on a lock
# named after the tree so pip and colcon never run twice concurrently on the same files.
if command -v flock >/dev/null 2>&1; then
  lock="${TMPDIR:-/tmp}/swarm-setup-$(printf '%s' "$root" | sha256sum | cut -c1-16).lock"
  exec 9>"$lock"
  if ! flock -n 9; then
    log "another setup.sh is running on this tree; waiting for it"
    flock 9
  fi
fi

sha_of_files() { cat "$@" | sha256sum | cut -d' ' -f1; }

# --- 1. system tools -------------------------------------------------------------------
missing=()
command -v cmake >/dev/null 2>&1 || missing+=(cmake)
command -v g++ >/dev/null 2>&1 || missing+=(g++)
command -v make >/dev/null 2>&1 || missing+=(make)
if ((${#missing[@]})); then
  [[ "$(id -u)" == 0 ]] || die "missing ${missing[*]}; install them (apt-get install ${missing[*]}) or run as root"
  log "installing ${missing[*]} with apt-get"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
log "tools: $(cmake --version | head -n1), g++ $(g++ -dumpversion)"

# --- 2. virtual environment ------------------------------------------------------------
python="${PYTHON:-python3.11}"
if [[ ! -x "$venv/bin/python" ]] || ! "$venv/bin/python" -c 'import sys' >/dev/null 2>&1; then
  command -v "$python" >/dev/null 2>&1 || die "$python not found (the ROS wheels need CPython 3.11; set PYTHON=...)"
  "$python" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' \
    || die "$python is not Python 3.11 (the ROS Jazzy wheels are cp311)"
  log "creating .venv with $("$python" --version)"
  rm -rf "$venv"
  "$python" -m venv "$venv"
  force=1
fi
# No `source activate`: it is not written for `set -u` callers; this is all it does for us.
export VIRTUAL_ENV="$venv"
export PATH="$venv/bin:$PATH"
"$venv/bin/python" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' \
  || die ".venv is not Python 3.11; remove it and run again"

# --- 3. requirements -------------------------------------------------------------------
[[ -f "$req" ]] || die "requirements.txt not found in $root"
want_main="requirements.txt $(sha_of_files "$req")"
want_test="requirements-test.txt $(sha_of_files "$req_test")"
have_main="" have_test=""
if [[ -f "$req_stamp" ]]; then
  have_main="$(sed -n 1p "$req_stamp")"
  have_test="$(sed -n 2p "$req_stamp")"
fi
if ((force)) || [[ "$have_main" != "$want_main" ]] || { ((with_test)) && [[ "$have_test" != "$want_test" ]]; }; then
  pip_args=(-r "$req")
  ((with_test)) && pip_args+=(-r "$req_test")
  log "installing requirements (pip install ${pip_args[*]##*/}) ..."
  start=$SECONDS
  rm -f "$req_stamp"   # a failed install must not leave a valid stamp behind
  # The grep drops pip's warnings about this machine's absent local index folders.
  if ! "$venv/bin/python" -m pip install -q --disable-pip-version-check "${pip_args[@]}" 2>&1 \
      | { grep -v "^WARNING: Location 'file:.*' is ignored" || true; }; then
    die "pip install failed (see above)"
  fi
  { echo "$want_main"; if ((with_test)); then echo "$want_test"; fi; } > "$req_stamp"
  log "requirements installed in $((SECONDS - start)) s"
else
  log "requirements up to date"
fi

# --- 4. CMake path fix -----------------------------------------------------------------
# The wheels were built in a manylinux image; their CMake exports name its Python and
# numpy include directories, which do not exist here and make the swarm_msgs build fail.
bad_prefix=/opt/python/cp311-cp311
mapfile -t bad_files < <(grep -rl "$bad_prefix" "$venv" --include='*.cmake' 2>/dev/null || true)
if ((${#bad_files[@]})); then
  py_inc="$("$venv/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['include'])")"
  np_inc="$("$venv/bin/python" -c 'import numpy; print(numpy.get_include())')"
  [[ -f "$py_inc/Python.h" ]] || die "Python headers not found in $py_inc (install python3.11-dev)"
  log "fixing hard-coded include paths in ${#bad_files[@]} CMake files"
  # numpy's path first: it contains the prefix that the second expression rewrites.
  sed -i -e "s#$bad_prefix/lib/python3.11/site-packages/numpy/_core/include#$np_inc#g" \
         -e "s#$bad_prefix/include/python3.11#$py_inc#g" "${bad_files[@]}"
  if grep -rl "$bad_prefix" "$venv" --include='*.cmake' >/dev/null 2>&1; then
    die "CMake files still reference $bad_prefix: $(grep -rl "$bad_prefix" "$venv" --include='*.cmake' | head -n3)"
  fi
else
  log "CMake include paths ok"
fi

# --- 5. colcon workspace ---------------------------------------------------------------
# Inputs of the build: everything in msgs/ (generated code) and each package's manifest
# files; Python sources are symlinked by --symlink-install and need no rebuild.
build_inputs() {
  local link pkg
  echo "root $root"
  echo "$want_main"
  for link in "$ws"/src/*; do
    pkg="$(readlink -f "$link")"
    # Top-level entries too: a new data folder in setup.py's data_files needs a rebuild.
    echo "package $(basename "$link") -> $pkg: $(ls -A "$pkg" | tr '\n' ' ')"
    if [[ -f "$pkg/CMakeLists.txt" ]]; then
      # ament_cmake package (swarm_msgs): every file feeds code generation.
      find "$pkg" -type f -not -path '*/__pycache__/*' -print0
    else
      # ament_python package: only the manifests and the ament index marker.
      find "$pkg" -maxdepth 1 -type f \( -name package.xml -o -name setup.py -o -name setup.cfg \) -print0
      [[ -d "$pkg/resource" ]] && find "$pkg/resource" -type f -print0
    fi | LC_ALL=C sort -z | xargs -0 -r sha256sum
  done
}
[[ -d "$ws/src" ]] || die "$ws/src not found"
# tf2_msgs (for /tf): the wheels have none, so ros2_ws builds the vendored copy
# (msgs/vendor/tf2_msgs, linked as ros2_ws/src/tf2_msgs), unless the prefix the build and
# scripts/env.sh use (.venv) has one already; then that one is used.
colcon_skip=()
if [[ -f "$venv/share/ament_index/resource_index/packages/tf2_msgs" ]]; then
  colcon_skip=(--packages-ignore tf2_msgs)
  rm -rf "$ws/build/tf2_msgs" "$ws/install/tf2_msgs"   # a stale vendored build must not shadow it
  log "tf2_msgs: using the installed one"
else
  log "tf2_msgs: not installed; building the vendored TFMessage (msgs/vendor/tf2_msgs)"
fi
want_build="$({ build_inputs; echo "skip ${colcon_skip[*]}"; } | sha256sum | cut -d' ' -f1)"
have_build="$(cat "$build_stamp" 2>/dev/null || true)"
if ((force)) || [[ "$want_build" != "$have_build" ]] || [[ ! -f "$ws/install/setup.bash" ]]; then
  # A build tree configured in another checkout (copied tree) confuses CMake: start clean.
  cache="$ws/build/swarm_msgs/CMakeCache.txt"
  home_dir="$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$cache" 2>/dev/null || true)"
  if [[ -f "$cache" && "$home_dir" != "$ws/src/swarm_msgs" && "$home_dir" != "$root/msgs" ]]; then
    log "build tree belongs to another checkout; cleaning ros2_ws/build and ros2_ws/install"
    rm -rf "$ws/build" "$ws/install"
  fi
  log "building ros2_ws with colcon ..."
  start=$SECONDS
  rm -f "$build_stamp"
  export CMAKE_PREFIX_PATH="$venv" AMENT_PREFIX_PATH="$venv"
  # Nor another sourced workspace: colcon would chain it into install/setup.bash.
  unset COLCON_PREFIX_PATH
  mkdir -p "$ws/log"
  if ! (cd "$ws" && colcon build --symlink-install "${colcon_skip[@]}" \
        --event-handlers console_direct- console_stderr- \
        --cmake-args -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF \
        > "$ws/log/colcon-build.out" 2>&1); then
    tail -n 40 "$ws/log/colcon-build.out" >&2
    die "colcon build failed (full output: ros2_ws/log/colcon-build.out)"
  fi
  echo "$want_build" > "$build_stamp"
  log "ros2_ws built in $((SECONDS - start)) s"
else
  log "ros2_ws up to date"
fi
# --- 6. A hint for `python -m ...` without scripts/env.sh (scripts/swarm_env_hint.py) --
site="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
cp "$root/scripts/swarm_env_hint.py" "$site/swarm_env_hint.py"
echo "import swarm_env_hint" > "$site/swarm_env_hint.pth"
log "done; use: source scripts/env.sh"
