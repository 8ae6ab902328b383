#!/usr/bin/env bash
# Installs what locbench needs to build and test on Debian (bookworm): a C toolchain,
# clang/libclang (bindgen for the opencv crate), OpenCV 4 headers and libraries, and
# pkg-config, and DejaVu Sans (the font the figures' text is drawn with). Safe to run
# again: it installs only what is missing.
set -euo pipefail

packages=(build-essential pkg-config clang libclang-dev libopencv-dev fonts-dejavu-core)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: installing the Rust toolchain with rustup"
  curl -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal
  # shellcheck disable=SC1091
  . "$HOME/.cargo/env"
fi
echo "setup: ok ($(cargo --version))"
