#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# Installs everything pepfap's build, tests, cross builds and benchmarks use, from Debian's
# packages. Run as root (or with sudo). Safe to run again.
set -euo pipefail
PKGS=(
  build-essential make libcmocka-dev            # host build and unit tests
  gcc-avr avr-libc simavr libsimavr-dev         # ATmega328P build and cycle counts
  gcc-arm-none-eabi libnewlib-arm-none-eabi     # Cortex-M0+/M4 builds
  qemu-system-arm                               # Cortex-M4 firmware run (MPS2-AN386), instruction counts
  qemu-user crossbuild-essential-i386 crossbuild-essential-s390x   # 32-bit and big-endian runs
  clang lld libclang-rt-14-dev                  # fuzzer, WebAssembly
  cmake pkgconf arduino-builder arduino-core-avr # packaging checks: CMake consumer, pkg-config, Arduino Uno build
  valgrind socat libxml2-utils librsvg2-bin     # callgrind, pty pairs, SVG checks, SVG -> PNG
  chromium python3                              # editor page test in a real browser (CDP driver)
  nodejs                                        # the 3-D head's wasm run outside the browser (test-face3d)
  tmux                                          # pepfap servo --calibrate driven through tmux (make test-cal)
  espeak-ng                                     # pepfap speak: phoneme times and audio (its libespeak-ng1)
  python3-numpy python3-scipy                   # tests/fit/jointfit.py: the joint calibration search (make joint-fit)
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=; [ "$(id -u)" = 0 ] || SUDO=sudo
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
else
  echo "setup: all packages present"
fi
