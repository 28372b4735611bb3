#!/usr/bin/env bash
# Sets up everything vistamp_ros needs on a fresh machine, unattended: a Python 3.11 or 3.12 venv with the ROS 2 Jazzy
# PyPI wheels and the science stack (requirements/runtime.txt pinned by requirements/constraints.txt), the
# interface packages of msg_defs/ (tf2_msgs, control_msgs' FollowJointTrajectory and zed_msgs' ObjectsStamped, which
# have no wheel, and vistamp_msgs) built and installed into that venv, and this package installed editable. Idempotent: every step
# records a hash of its inputs and is skipped on a rerun whose inputs did not change (a rerun with nothing to do
# takes well under a second).
#
# Usage: scripts/setup.sh            (or: make setup)
# Environment:
#   VENV=dir      the venv to create/update (default: <repo>/.venv)
#   PYTHON=exe    the interpreter to create it with, 3.11 or 3.12 (default: python3.11, else python3.12, else python3)
#   FORCE=1       redo every step
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${VENV:-$ROOT/.venv}"
case "$VENV" in /*) ;; *) VENV="$ROOT/$VENV" ;; esac
STAMPS="$VENV/.vistamp_setup"
REQ="$ROOT/requirements/runtime.txt"
CON="$ROOT/requirements/constraints.txt"
MSG_DEFS="$ROOT/msg_defs"

# A python started from another ROS-wheels venv leaks the bootstrapper's guard variable; ours must set its own
# library path.
unset _ROS_WHEELS_BOOTSTRAP_COMPLETE || true
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1 PIP_PROGRESS_BAR=off

log() { printf '[setup] %s\n' "$*"; }
die() { printf '[setup] ERROR: %s\n' "$*" >&2; exit 1; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f s", b - a }'; }

hash_files() {  # hash_files FILE... -> one sha256 over names and contents
  sha256sum "$@" | sha256sum | cut -d' ' -f1
}
hash_tree() {  # hash_tree DIR -> sha256 over every source file below DIR (build outputs excluded)
  (cd "$1" && find . -type f ! -path './build/*' ! -path '*/__pycache__/*' ! -name '*.pyc' -print0 \
     | LC_ALL=C sort -z | xargs -0 sha256sum) | sha256sum | cut -d' ' -f1
}
stamp_ok() { [[ "${FORCE:-0}" != 1 && -f "$STAMPS/$1" && "$(cat "$STAMPS/$1")" == "$2" ]]; }
stamp_set() { mkdir -p "$STAMPS" && printf '%s\n' "$2" >"$STAMPS/$1"; }

T0="$(now)"
[[ -f "$REQ" && -f "$CON" ]] || die "missing $REQ or $CON"
for pkg in tf2_msgs control_msgs zed_msgs vistamp_msgs; do [[ -f "$MSG_DEFS/$pkg/pyproject.toml" ]] || die "missing $MSG_DEFS/$pkg/pyproject.toml"; done

# Several shells (make test in two terminals) must not install into one venv at the same time.
LOCK="${TMPDIR:-/tmp}/vistamp-setup-$(printf '%s' "$VENV" | sha256sum | cut -c1-16).lock"
exec 9>"$LOCK"
if command -v flock >/dev/null; then
  flock -w 1800 9 || die "another setup of $VENV holds $LOCK for more than 30 min"
fi

# 1. The venv. The ROS 2 Jazzy wheels exist for cp311 and cp312 (Jazzy's Ubuntu 24.04 has 3.12).
SUPPORTED="3.11 3.12"
supported() { [[ " $SUPPORTED " == *" $1 "* ]]; }
if [[ -z "${PYTHON:-}" ]]; then
  if command -v python3.11 >/dev/null; then PYTHON=python3.11
  elif command -v python3.12 >/dev/null; then PYTHON=python3.12
  else PYTHON=python3; fi
fi
if [[ -x "$VENV/bin/python" ]]; then
  have="$("$VENV/bin/python" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null || echo broken)"
  if ! supported "$have"; then
    if [[ -d "$STAMPS" ]]; then
      log "venv $VENV has Python $have, not one of $SUPPORTED: recreating it"
      rm -rf "$VENV"
    else
      die "$VENV exists with Python $have (not one of $SUPPORTED) and was not made by this script: remove it or set VENV"
    fi
  fi
fi
if [[ ! -x "$VENV/bin/python" ]]; then
  ver="$("$PYTHON" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)" \
    || die "cannot run $PYTHON (set PYTHON=/path/to/python3.11 or python3.12)"
  supported "$ver" || die "$PYTHON is Python $ver; the ROS 2 Jazzy wheels need one of $SUPPORTED (set PYTHON=...)"
  t="$(now)"
  log "creating venv $VENV with $PYTHON"
  "$PYTHON" -m venv "$VENV"
  rm -rf "$STAMPS"
  log "venv created ($(since "$t"))"
fi
PY="$VENV/bin/python"
SITE="$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"

# 2. Runtime requirements (pinned). pip itself is pinned in constraints.txt too.
h_req="$(hash_files "$ROOT"/requirements/*.txt)"
if stamp_ok requirements "$h_req"; then
  log "requirements: up to date"
else
  t="$(now)"
  log "installing requirements/runtime.txt with requirements/constraints.txt (a fresh venv takes a few minutes)"
  "$PY" -m pip install -q --upgrade pip -c "$CON"
  "$PY" -m pip install -q -r "$REQ" -c "$CON"
  stamp_set requirements "$h_req"
  # built against what was just installed: rebuild
  rm -f "$STAMPS/tf2_msgs" "$STAMPS/control_msgs" "$STAMPS/zed_msgs" "$STAMPS/vistamp_msgs"
  log "requirements installed ($(since "$t"))"
fi

# 3. This package, editable (console scripts into $VENV/bin, config/ read from the checkout).
h_pkg="$(hash_files "$ROOT/setup.py" "$ROOT/setup.cfg" "$ROOT/package.xml")-$ROOT"
if stamp_ok vistamp_ros "$h_pkg" && "$PY" -c 'import sys, importlib.util as u; sys.exit(u.find_spec("vistamp_ros") is None)'; then
  log "vistamp_ros (editable): up to date"
else
  t="$(now)"
  log "installing vistamp_ros editable from $ROOT"
  (cd "$ROOT" && "$PY" -m pip install -q --no-deps -e .)
  stamp_set vistamp_ros "$h_pkg"
  log "vistamp_ros installed ($(since "$t"))"
fi

# 4. Warm-up, in the background while the interface packages build (it needs only the planning core): compile the
#    numba kernels (cached next to the sources) and fill the robot-model caches (sphere covers, pair and clearance
#    tables), so the first query after an install does not pay for them.
h_warm="$(hash_tree "$ROOT/vistamp_ros")-$(hash_tree "$ROOT/config")-$h_pkg"
warm_pid=""
warm_log="$VENV/.vistamp_setup_warmup.log"
if stamp_ok warmup "$h_warm"; then
  log "warm-up (numba kernels, robot-model caches): up to date"
else
  t_warm="$(now)"
  log "warm-up in the background: compiling the numba kernels, filling the robot-model caches (~2-4 min cold)"
  (cd "$ROOT" && exec "$PY" -m vistamp_ros.benchmark.warmup) >"$warm_log" 2>&1 &
  warm_pid=$!
  trap 'kill "$warm_pid" 2>/dev/null || true' EXIT
fi

# 5. The interface packages: each ament_cmake package built with scikit-build-core and installed into the venv
#    prefix (tf2_msgs, control_msgs, zed_msgs: upstream's definitions, no wheel exists -- of control_msgs only the
#    FollowJointTrajectory action and its two messages, of zed_msgs only ObjectsStamped and its parts; vistamp_msgs:
#    ours).
build_msgs() {  # build_msgs NAME IMPORT_CHECK
  local name="$1" check="$2" dir="$MSG_DEFS/$1" h t buildlog
  h="$(hash_tree "$dir")-$(hash_tree "$MSG_DEFS/cmake")-$h_req"
  if stamp_ok "$name" "$h" && "$PY" -c "$check" 2>/dev/null; then
    log "$name: up to date"
    return
  fi
  t="$(now)"
  log "building $name (rosidl, C/C++/Python typesupport; ~30-60 s on 2 cores)"
  buildlog="$VENV/.vistamp_setup_$name.log"
  mkdir -p "$STAMPS"
  if ! CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-$(nproc)}" \
      "$PY" -m pip install -v --no-build-isolation --no-deps --force-reinstall "$dir" >"$buildlog" 2>&1; then
    tail -n 60 "$buildlog" >&2
    die "building $name failed (full log: $buildlog)"
  fi
  "$PY" -c "$check" || die "$name was installed but does not import (build log: $buildlog)"
  stamp_set "$name" "$h"
  log "$name installed ($(since "$t"))"
}
build_msgs tf2_msgs 'from tf2_msgs.msg import TFMessage'
build_msgs control_msgs 'from control_msgs.action import FollowJointTrajectory'
build_msgs zed_msgs 'from zed_msgs.msg import ObjectsStamped'
build_msgs vistamp_msgs 'from vistamp_msgs.srv import PlanToIlluminate; from vistamp_msgs.action import Illuminate'

if [[ -n "$warm_pid" ]]; then
  if ! wait "$warm_pid"; then
    cat "$warm_log" >&2
    die "warm-up failed: a planner crashed (log: $warm_log)"
  fi
  trap - EXIT
  cat "$warm_log"
  stamp_set warmup "$h_warm"
  log "warm-up done ($(since "$t_warm"))"
fi

log "ready: $VENV ($(since "$T0"))"
