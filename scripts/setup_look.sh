#!/usr/bin/env bash
# Installs what scripts/look_at_recording.py needs: Chromium and tesseract from Debian, the
# Rerun viewer of the pinned version and playwright from PyPI. Not needed to build or test
# locbench; CI uses it to look at the smoke recording. Safe to run again.
set -euo pipefail

"$(dirname "$0")/apt_install_missing.sh" chromium tesseract-ocr
python3 -m pip --version >/dev/null 2>&1 || "$(dirname "$0")/apt_install_missing.sh" python3-pip
wanted=(rerun-sdk==0.36.3 playwright numpy pillow)
# Debian's own Python refuses installs outside a virtual environment (PEP 668); these are
# tools for looking, not part of the project, so install them for the user there.
python3 -m pip install --quiet --disable-pip-version-check "${wanted[@]}" 2>/dev/null \
  || python3 -m pip install --quiet --disable-pip-version-check --user --break-system-packages "${wanted[@]}"
echo "setup_look: ok ($(rerun --version 2>/dev/null | head -1))"
