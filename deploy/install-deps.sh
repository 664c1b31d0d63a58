#!/usr/bin/env bash
# Installs the Debian 12 packages skysep builds and runs with (idempotent), then reports which
# BLAS LibTorch will use. Run as root or with sudo available.
# --python also installs what the Python package (python/, docs/python.md) and its tests need;
# --dashboard what `skysep monitor --http` (docs/monitoring.md) and its browser test need;
# --test what only the test suite and CI need (nftables: the multi-host network-fault cases;
# clang-format-14: deploy/format.sh).
set -euo pipefail
with_python=0
with_dashboard=0
with_test=0
for arg in "$@"; do
  case "$arg" in
    --python) with_python=1 ;;
    --dashboard) with_dashboard=1 ;;
    --test) with_test=1 ;;
    *) echo "install-deps: unknown argument '$arg' (known: --python, --dashboard, --test)" >&2; exit 2 ;;
  esac
done

PACKAGES=(
  build-essential cmake pkg-config
  libtorch-dev libopenblas0-openmp
  libgloo-dev          # c10d's Gloo headers: data-parallel learners
  cyclonedds-dev cyclonedds-tools
  libexpat1-dev        # DDS Security: the run's section put into the DDS XML by a real parse
  libprotobuf-dev protobuf-compiler
  zlib1g-dev           # skysep checkpoint upgrade: the code files of a format-1 checkpoint
  libonnx-dev          # skysep export --onnx: the model built and checked with ONNX's own code
  libspdlog-dev libeigen3-dev libcli11-dev
  libgtest-dev libbenchmark-dev
  libcairo2-dev libjemalloc-dev
  python3-matplotlib   # skysep report: figures 6-8
  openssl              # DDS Security: the run's certificates (deploy/security)
)
if [ "$with_python" -eq 1 ]; then
  # The Python package, for Debian's /usr/bin/python3.
  PACKAGES+=(python3 python3-dev pybind11-dev python3-numpy python3-pytest)
fi
if [ "$with_dashboard" -eq 1 ]; then
  # The monitor's web server; Debian's Chromium for the dashboard's browser test.
  PACKAGES+=(libcpp-httplib-dev chromium)
fi
if [ "$with_test" -eq 1 ]; then
  # Network namespaces and the faults put into them (tests/integration/multihost_test.sh).
  PACKAGES+=(iproute2 nftables)
  PACKAGES+=(clang-format-14)  # deploy/format.sh, CI's format check
  # What ../shared/thirdparty's BlueSky, Gymnasium and PettingZoo need (its setup.sh would
  # install them itself, in the middle of a test): tests/python/with_thirdparty.sh.
  PACKAGES+=(python3-scipy python3-pandas python3-msgpack python3-zmq python3-yaml
             python3-cloudpickle python3-typing-extensions)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${#missing[@]} package(s): ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
fi

# ONNX Runtime for Node (npm; its CPU library is in the package, ONNXRUNTIME_NODE_INSTALL=skip
# stops its postinstall fetching GPU files): the exported policies' check
# (tests/export/onnx_export_test.sh). Into deploy/.node/, which the tests read.
if [ "$with_test" -eq 1 ]; then
  node_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/.node"
  if [ ! -f "$node_dir/node_modules/onnxruntime-node/package.json" ]; then
    if ! command -v npm > /dev/null; then
      SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
      DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends npm
    fi
    mkdir -p "$node_dir"
    if ONNXRUNTIME_NODE_INSTALL=skip npm install --prefix "$node_dir" --no-audit --no-fund \
         --loglevel=error onnxruntime-node@1.31.1 > "$node_dir/install.log" 2>&1; then
      echo "install-deps: onnxruntime-node 1.31.1 in $node_dir"
    else
      echo "install-deps: WARNING: npm could not install onnxruntime-node ($node_dir/install.log);" \
           "the ONNX Runtime check of exported policies will skip"
    fi
  fi
fi

blas=$(readlink -f /usr/lib/x86_64-linux-gnu/libblas.so.3 2>/dev/null || echo "none")
echo "install-deps: libblas.so.3 -> $blas"
case "$blas" in
  *openblas*) ;;
  *) echo "install-deps: WARNING: LibTorch will use the slow reference BLAS (~40x slower updates);" \
          "select OpenBLAS: update-alternatives --config libblas.so.3-x86_64-linux-gnu" ;;
esac
