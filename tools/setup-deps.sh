#!/usr/bin/env bash
# Installs the Debian 12 packages imurt needs to build and test. Idempotent; quiet when all are present.
set -euo pipefail
pkgs=(cmake g++ make pkg-config git libeigen3-dev libserialport-dev linux-libc-dev libgtest-dev libgmock-dev
      libbenchmark-dev libyaml-cpp-dev libcli11-dev libceres-dev libboost-dev libreaderwriterqueue-dev
      python3 clang-format-14 clang-tidy-14 clang-14 libclang-rt-14-dev
      cyclonedds-dev cyclonedds-tools libsystemd-dev libfastrtps-dev fastddsgen  # imurtd (DDS, sd_notify)
      qemu-system-x86 linux-image-amd64 busybox-static kmod cpio udev can-utils) # the VM tier (tests/vm)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup-deps: installing ${missing[*]}" >&2
  sudo_cmd=()
  [[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
