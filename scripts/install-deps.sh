#!/usr/bin/env bash
# Installs the Debian packages the build needs, only those that are missing:
#   pkg-config, libhdf5-dev   the hdf5-metno crate links Debian's libhdf5 (1.10) for fields.h5;
#   libfontconfig1-dev, libfreetype-dev, fonts-dejavu-core
#                             plotters' TrueType backend and a font for the PNG plots.
# Runs apt-get as root, or through sudo when that is available; does nothing when all are present.
set -euo pipefail
need=()
for pkg in pkg-config libhdf5-dev libfontconfig1-dev libfreetype-dev fonts-dejavu-core; do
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
