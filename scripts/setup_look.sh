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
python3 -m pip install --quiet --disable-pip-version-check rerun-sdk==0.36.3 playwright numpy pillow
echo "setup_look: ok ($(rerun --version 2>/dev/null | head -1))"
