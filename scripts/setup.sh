#!/usr/bin/env bash
# Installs what locbench needs to build and test on Debian (bookworm): a C toolchain,
# clang/libclang (bindgen for the opencv crate), OpenCV 4 headers and libraries, and
# pkg-config, and DejaVu Sans (the font the figures' text is drawn with). Safe to run
# again: it installs only what is missing.
set -euo pipefail

"$(dirname "$0")/apt_install_missing.sh" build-essential pkg-config clang libclang-dev libopencv-dev fonts-dejavu-core

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: installing the Rust toolchain with rustup"
  curl -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal
  # shellcheck disable=SC1091
  . "$HOME/.cargo/env"
fi
echo "setup: ok ($(cargo --version))"
