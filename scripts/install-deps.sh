#!/usr/bin/env bash
# Installs what the build, the tests and the figures need from Debian's packages; does nothing
# when everything is already there (safe to run every time).
set -euo pipefail
packages=(build-essential cmake pkg-config libsundials-dev libeigen3-dev libhdf5-dev libfmt-dev
          catch2 libtomlplusplus-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev
          python3 python3-numpy python3-matplotlib python3-h5py libopenmpi-dev openmpi-bin)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "install-deps: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
fi
