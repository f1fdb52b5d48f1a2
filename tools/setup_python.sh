#!/usr/bin/env bash
# Creates a Python venv with the PyPI packages of the independent checks: the MCAP readers
# (tools/validate_mcap.py) and VTK's own readers (tools/check_export.py).
#   venv: ${SYPKA_VENV:-$HOME/.cache/sypka-venv}; packages: mcap, mcap-protobuf-support, vtk
# Idempotent: if the venv already imports the packages, nothing is installed.
# The last line of stdout is the venv's python path, e.g.
#   PY="$(bash tools/setup_python.sh | tail -n 1)"; "$PY" tools/validate_mcap.py out.mcap
# Needs python3 (3.8+) with the venv module. On Debian that is the python3-venv package; if
# it is missing and we are root (or have sudo), it is installed with apt-get.
set -euo pipefail

VENV="${SYPKA_VENV:-$HOME/.cache/sypka-venv}"
PYTHON="${PYTHON:-python3}"
PACKAGES=(mcap mcap-protobuf-support vtk)
IMPORT_CHECK='import mcap, mcap.reader, mcap.stream_reader, mcap_protobuf.decoder, vtk'

die() { echo "setup_python.sh: $*" >&2; exit 1; }
log() { echo "setup_python.sh: $*" >&2; }

command -v "$PYTHON" >/dev/null || die "$PYTHON not found (apt-get install -y python3 python3-venv)"

py="$VENV/bin/python"
if [ -x "$py" ] && "$py" -c "$IMPORT_CHECK" 2>/dev/null; then
  log "venv $VENV already has ${PACKAGES[*]}"
  echo "$py"
  exit 0
fi

make_venv() { "$PYTHON" -m venv "$VENV"; }

if [ ! -x "$py" ] || ! "$py" -m pip --version >/dev/null 2>&1; then
  log "creating venv $VENV with $("$PYTHON" --version 2>&1)"
  rm -rf "$VENV"
  mkdir -p "$(dirname "$VENV")"
  if ! make_venv; then
    # Debian's python3 ships without ensurepip unless python3-venv (python3.X-venv) is installed.
    rm -rf "$VENV"
    if command -v apt-get >/dev/null; then
      if [ "$(id -u)" = 0 ]; then SUDO=; elif command -v sudo >/dev/null; then SUDO=sudo; else
        die "python3 -m venv failed and cannot apt-get install python3-venv (need root or sudo)"; fi
      pyver="$("$PYTHON" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')"
      log "python3 -m venv failed; installing python3-venv / python$pyver-venv with apt-get"
      $SUDO apt-get update
      DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y python3-venv "python$pyver-venv" \
        || DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y python3-venv \
        || die "apt-get install python3-venv failed"
      make_venv || die "python3 -m venv $VENV failed even after installing python3-venv"
    else
      die "python3 -m venv $VENV failed (is the venv module / ensurepip installed?)"
    fi
  fi
fi
[ -x "$py" ] || die "venv has no $py"

log "pip install ${PACKAGES[*]}"
"$py" -m pip install --disable-pip-version-check --quiet "${PACKAGES[@]}" >&2 \
  || die "pip install ${PACKAGES[*]} failed"
"$py" -c "$IMPORT_CHECK" || die "packages installed but '$IMPORT_CHECK' fails"
log "ready: $("$py" -m pip list --disable-pip-version-check 2>/dev/null | grep -Ei '^(mcap|mcap-protobuf-support|protobuf) ' | tr -s ' ' | paste -sd, -)"
echo "$py"
