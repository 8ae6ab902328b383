#!/usr/bin/env bash
# Installs what scripts/look_at_recording.py needs: Chromium and tesseract from Debian, the
# Rerun viewer of the pinned version and playwright from PyPI. Not needed to build or test
# locbench; CI uses it to look at the smoke recording. Safe to run again.
set -euo pipefail

packages=(chromium tesseract-ocr)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "setup_look: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
python3 -m pip --version >/dev/null 2>&1 || missing_pip=1
if [ "${missing_pip:-0}" = 1 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends python3-pip >/dev/null
fi
wanted=(rerun-sdk==0.36.3 playwright numpy pillow)
# Debian's own Python refuses installs outside a virtual environment (PEP 668); these are
# tools for looking, not part of the project, so install them for the user there.
python3 -m pip install --quiet --disable-pip-version-check "${wanted[@]}" 2>/dev/null \
  || python3 -m pip install --quiet --disable-pip-version-check --user --break-system-packages "${wanted[@]}"
echo "setup_look: ok ($(rerun --version 2>/dev/null | head -1))"
