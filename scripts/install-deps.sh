#!/usr/bin/env bash
# Installs every Debian 12 package that graspforge's build, tests, demo and training need.
# Idempotent: when everything is present it only checks (well under a second).
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git
  # libraries (see README: each for what it does best)
  libeigen3-dev libpcl-dev libcgal-dev libassimp-dev libopencv-dev libbullet-dev libbullet-extras-dev
  libnlopt-cxx-dev libembree-dev libqhull-dev libtbb-dev libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libyaml-cpp-dev libpng-dev libdeflate-dev libgtest-dev libgmock-dev libbenchmark-dev
  # HDF5 (C++ API): ACRONYM export and BigBIRD import
  libhdf5-dev
  # training scripts (Debian's PyTorch; OpenBLAS so small matrices are not 10x slower) and the
  # Open3D reference in the fusion benchmark
  python3 python3-numpy python3-yaml python3-pil python3-torch python3-torchvision libopenblas0-openmp
  python3-open3d
  # the independent reader of exported ACRONYM files in the tests
  python3-h5py
  # scripts/slurm/submit-dataset.sh's test: a one-node Slurm cluster that tests/slurm_test.sh starts
  # itself (without recommends: 6 packages, slurm-wlm pulls in 34; Slurm's own services do not start
  # without /etc/slurm/slurm.conf, and the test never uses them)
  slurmctld slurmd slurm-client munge
  # the benchmarks' peak memory of each command they run (GNU time's %M: its child's own peak)
  time
  # `graspforge report`'s test loads the page in headless Chromium (the screenshot, every image resolved)
  chromium
  # `make fuzz` (fuzz/README.md): libFuzzer and the sanitizers' runtimes come with clang
  clang libclang-rt-dev
)
if [ -n "${GF_EXTRA_PACKAGES:-}" ]; then
  # shellcheck disable=SC2206
  PACKAGES+=(${GF_EXTRA_PACKAGES})
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
