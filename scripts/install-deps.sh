#!/usr/bin/env bash
# Installs the Debian packages the build needs, only those that are missing:
#   pkg-config, libhdf5-dev   the hdf5-metno crate links Debian's libhdf5 (1.10) for fields.h5;
#   libfontconfig1-dev, libfreetype-dev, fonts-dejavu-core
#                             plotters' TrueType backend and a font for the PNG plots.
# With --mpi also, for `cargo build -p cli --features mpi` (sweeps over MPI ranks):
#   libopenmpi-dev, openmpi-bin   Open MPI, which the mpi crate links and whose mpirun starts ranks;
#   libclang-dev                  bindgen's libclang, for the mpi crate's bindings.
# With --python also, for the Python package (crates/python, built by maturin through pip):
#   python3, python3-venv, python3-pip   the interpreter pyo3 builds for, and a virtual environment.
# Runs apt-get as root, or through sudo when that is available; does nothing when all are present.
set -euo pipefail
packages=(pkg-config libhdf5-dev libfontconfig1-dev libfreetype-dev fonts-dejavu-core)
case "${1:-}" in
  "") ;;
  --mpi) packages+=(libopenmpi-dev openmpi-bin libclang-dev) ;;
  --python) packages+=(python3 python3-venv python3-pip) ;;
  *) echo "usage: $0 [--mpi | --python]" >&2; exit 2 ;;
esac
need=()
for pkg in "${packages[@]}"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
[ ${#need[@]} -eq 0 ] && exit 0
echo "installing Debian packages: ${need[*]}" >&2
if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "error: missing Debian packages (${need[*]}) and neither root nor sudo to install them;" >&2
  echo "       install them with: apt-get install ${need[*]}" >&2
  exit 2
fi
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq "${need[@]}" >/dev/null
