#!/usr/bin/env bash
# Installs the Debian packages that sinew's build and tests need and that are missing, and the
# viewer's npm packages (three.js; with --test also the glTF-Validator and playwright-core).
# Works as root, or as a normal user through sudo; running it twice installs nothing twice.
#   scripts/setup.sh          what the knee example and its viewer need
#   scripts/setup.sh --test   and what the tests and scripts/figures.sh need: clang-format,
#                             clang and libomp-dev (the Clang compile test, ThreadSanitizer with
#                             Archer), libclang-rt-dev (libFuzzer and the sanitizers' runtimes),
#                             libmujoco-dev (the Hill muscle's peer check), python3-meshio,
#                             python3-matplotlib, python3-nibabel (the NIfTI test's independent
#                             writer), pybind11-dev, python3-dev, python3-numpy and python3-pytest
#                             (the Python module and its tests), chromium
#   scripts/setup.sh --bench  and what benchmarks/ needs beyond the build: libbullet-dev (the
#                             peer in bench_bullet), libmujoco-dev (mujoco_knee), valgrind
#                             (callgrind_precision.sh), python3-matplotlib and python3-meshio (the plots)
set -euo pipefail

pkgs=(cmake make g++ libeigen3-dev catch2 libbenchmark-dev zlib1g-dev libpng-dev)
test=0
if [ "${1:-}" = "--test" ]; then
  test=1
  pkgs+=(clang-format clang libomp-dev libclang-rt-dev libmujoco-dev python3-meshio python3-matplotlib python3-nibabel
    pybind11-dev python3-dev python3-numpy python3-pytest chromium)
elif [ "${1:-}" = "--bench" ]; then
  pkgs+=(libbullet-dev libmujoco-dev valgrind python3-matplotlib python3-meshio)
fi
# Node.js and npm for the viewer's packages, from Debian unless the machine has them already
command -v node >/dev/null 2>&1 || pkgs+=(nodejs)
command -v npm >/dev/null 2>&1 || pkgs+=(npm)

missing=()
for p in "${pkgs[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all packages present (${pkgs[*]})"
else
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
fi

# the viewer's packages, at the versions of examples/viewer/package-lock.json
viewer="$(dirname "$0")/../examples/viewer"
need=(three)
[ "$test" -eq 1 ] && need+=(gltf-validator playwright-core)
for p in "${need[@]}"; do
  if [ ! -f "$viewer/node_modules/$p/package.json" ]; then
    echo "setup: installing the viewer's npm packages (examples/viewer/package-lock.json)"
    if [ "$test" -eq 1 ]; then
      (cd "$viewer" && npm ci --no-audit --no-fund --loglevel=error)
    else
      (cd "$viewer" && npm ci --omit=dev --no-audit --no-fund --loglevel=error)
    fi
    break
  fi
done
