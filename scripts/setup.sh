#!/usr/bin/env bash
# Installs the Debian packages that sinew's build and tests need and that are missing.
# Works as root, or as a normal user through sudo; running it twice installs nothing twice.
set -euo pipefail

pkgs=(cmake make g++ libeigen3-dev catch2 libbenchmark-dev zlib1g-dev libpng-dev)
if [ "${1:-}" = "--test" ]; then
  pkgs+=(clang-format)
fi

missing=()
for p in "${pkgs[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all packages present (${pkgs[*]})"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "setup: missing ${missing[*]}; run as root or install sudo" >&2
  exit 1
fi
echo "setup: installing ${missing[*]}"
"${as_root[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
