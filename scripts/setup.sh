#!/usr/bin/env bash
# Installs the Debian 12 packages the build needs, when they are missing.
#   scripts/setup.sh [extra packages...]
set -euo pipefail
packages=(cmake ninja-build g++ libeigen3-dev libboost-dev nlohmann-json3-dev libcli11-dev catch2 doxygen graphviz
  libopenmpi-dev openmpi-bin "$@")
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo=""
  if [ "$(id -u)" != 0 ]; then
    command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install ${missing[*]}" >&2; exit 1; }
    sudo=sudo
  fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
