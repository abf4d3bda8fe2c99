#!/usr/bin/env bash
# Sets up labial on a Debian 12 machine, as root: installs every Debian package the project needs
# (scripts/packages.txt), configures, builds with -j2 and installs the `labial` program on the PATH.
# Idempotent: packages already present are not fetched again, and `apt-get update` runs at most once.
#
#   scripts/setup.sh            # release build in build/release, installed to /usr/local
#   PRESET=dev scripts/setup.sh # another CMake preset
set -euo pipefail

top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
preset=${PRESET:-release}
jobs=${JOBS:-2}

if [[ $(id -u) -ne 0 ]]; then
  echo "setup.sh: run as root (it installs Debian packages with apt-get)" >&2
  exit 2
fi

mapfile -t wanted < <(sed -e 's/#.*//' -e '/^[[:space:]]*$/d' "$top/scripts/packages.txt")
missing=()
for pkg in "${wanted[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)
  [[ $status == "install ok installed" ]] || missing+=("$pkg")
done
if ((${#missing[@]})); then
  echo "setup.sh: installing ${#missing[@]} Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup.sh: all ${#wanted[@]} Debian packages present"
fi

cd "$top"
cmake --preset "$preset" -DLABIAL_WERROR="${LABIAL_WERROR:-OFF}"
cmake --build --preset "$preset" -j "$jobs"
cmake --install "build/$preset" --prefix /usr/local
echo "setup.sh: installed $(command -v labial) ($(labial --version))"
# The Python module, for Debian's python3 (from outside the source tree, so that the installed one
# is what imports).
(cd / && /usr/bin/python3 -c 'import labial; print("setup.sh: installed Python module", labial.__file__)')
