#!/usr/bin/env bash
# Installs the Debian 12 packages hilrig builds and tests with. Idempotent: packages already
# present are left alone and apt is not touched at all when nothing is missing.
set -euo pipefail

packages=(
  build-essential pkg-config
  liblcm-dev liblcm-bin liblcm-java libglib2.0-dev   # pkg-config lcm needs glib's .pc
  default-jdk-headless                               # javac for the types jar (make spy)
  default-jre libjchart2d-java                       # lcm-spy's windows (AWT on X) and its field plots (jchart2d)
  xvfb                                               # a display for the lcm-spy plot test (spy_plot.sh)
  libsundials-dev                                    # CVODE for the plant
  libeigen3-dev                                      # model algebra (modal analysis), C++ behind C headers
  libyaml-dev                                        # rig configuration
  libcmocka-dev                                      # unit tests
  libsodium-dev                                      # authenticated teleoperation (crypto_auth)
  libopencv-dev fonts-dejavu-core ffmpeg             # the video tools (rig-render, rig-overlay; µε glyphs);
                                                     #   ffmpeg reads their videos back in the tests
  python3-matplotlib python3-numpy python3-venv      # plots; the project's venv (build/venv)
  can-utils                                          # candump/cansend, the CAN backend's tests
  qemu-system-x86 busybox-static cpio                # the vcan test on kernels without CAN
  tmux                                               # the interactive teleop test
  rt-tests                                           # cyclictest baseline for make bench
  valgrind                                           # the no-allocation test
  clang-format                                       # the style test (.clang-format)
  iproute2 python3
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "install-deps: not root and no sudo; install: ${missing[*]}" >&2; exit 1; }
    sudo="sudo"
  fi
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -q
  $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# The project's own Python (plots, the independent CANopen peer): Debian's python3 with its
# matplotlib and numpy, plus the PyPI packages Debian does not have (mcap: rig-export's MCAP
# writer, with the compressors it imports; msgpack: python-can's udp_multicast bus, the CAN transport
# of tests/integration/can_udpmc.sh).
venv="$(cd "$(dirname "$0")/.." && pwd)/build/venv"
pip_packages=(canopen==2.4.1 python-can==4.6.1 msgpack==1.1.2 mcap==1.6.0 lz4==4.4.5 zstandard==0.26.0)
if ! "$venv/bin/python" -c 'import canopen, can, msgpack, matplotlib, mcap' 2>/dev/null; then
  echo "install-deps: creating $venv (${pip_packages[*]})"
  /usr/bin/python3 -m venv --system-site-packages "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check "${pip_packages[@]}"
fi

# Foxglove's own MCAP reader (@mcap/core with @mcap/support's decompressors: what Foxglove and
# Lichtblick open a file with), pinned by tests/integration/foxglove/package-lock.json, for the
# export test: Node.js from Debian when the machine has none, the packages in build/node.
node_dir="$(cd "$(dirname "$0")/.." && pwd)/build/node"
lock_dir="$(cd "$(dirname "$0")/.." && pwd)/tests/integration/foxglove"
if ! command -v npm > /dev/null; then
  echo "install-deps: installing nodejs npm"
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo="sudo"
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends nodejs npm
fi
if ! cmp -s "$lock_dir/package-lock.json" "$node_dir/package-lock.json" ||
  [ ! -f "$node_dir/node_modules/@mcap/core/package.json" ]; then
  echo "install-deps: installing @mcap/core and @mcap/support into $node_dir"
  mkdir -p "$node_dir"
  cp "$lock_dir/package.json" "$lock_dir/package-lock.json" "$node_dir/"
  (cd "$node_dir" && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error)
fi
