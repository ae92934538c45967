#!/usr/bin/env bash
# Installs the Debian 12 packages hilrig builds and tests with. Idempotent: packages already
# present are left alone and apt is not touched at all when nothing is missing.
set -euo pipefail

packages=(
  build-essential pkg-config
  liblcm-dev liblcm-bin liblcm-java libglib2.0-dev   # pkg-config lcm needs glib's .pc
  default-jdk-headless                               # javac for the types jar; lcm-spy runs on it
  libsundials-dev                                    # CVODE for the plant
  libeigen3-dev                                      # model algebra (modal analysis), C++ behind C headers
  libyaml-dev                                        # rig configuration
  libcmocka-dev                                      # unit tests
  rt-tests                                           # cyclictest baseline for make bench
  valgrind                                           # the no-allocation test
  iproute2 python3
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: not root and no sudo; install: ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
