#!/usr/bin/env bash
# Installs the Debian 12 packages MDMP Studio needs. Idempotent: installs only what is missing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libopenblas-dev libopenblas0-pthread libdnnl-dev nlohmann-json3-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-torch python3-numpy
  assimp-testmodels libassimp-dev
  libegl-dev libgles-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libopencv-dev libx264-dev libdeflate-dev libpng-dev
  libfreetype-dev fonts-dejavu-core python3-matplotlib python3-jsonschema
  libglfw3-dev libimgui-dev xvfb xauth x11-utils xdotool
  clang libclang-rt-14-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get -o DPkg::Lock::Timeout=600 update -qq
$sudo apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}"
