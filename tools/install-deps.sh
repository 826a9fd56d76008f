#!/usr/bin/env bash
# Installs Tilecast's build and test dependencies from Debian 12 packages.
# Idempotent: apt-get install skips what is already there. Run as root or with sudo.
set -euo pipefail

packages=(
  build-essential cmake pkg-config ninja-build
  libtbb-dev libhwy-dev
  libopenimageio-dev openimageio-tools
  libzmq3-dev cppzmq-dev
  liblz4-dev libzstd-dev zlib1g-dev libdeflate-dev
  catch2 libbenchmark-dev
  libcli11-dev nlohmann-json3-dev
  libgdcm-dev libnifti2-dev fonts-dejavu-core
  libglfw3-dev libimgui-dev libgl-dev libgl1-mesa-dri xvfb xauth
  clang-14 libfuzzer-14-dev
  python3 python3-zmq python3-lz4 python3-numpy python3-matplotlib
  iproute2
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq || echo "install-deps: apt-get update failed; trying the cached package lists" >&2
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
