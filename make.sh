#!/bin/sh
# The README's commands on any Debian 12, even one with nothing installed (no make, no
# compiler): installs the packages Pelton needs (root, or sudo), then runs make.
#   ./make.sh run     the coupled shock tube: results/ and plots
#   ./make.sh test    the whole test suite (what CI runs)
# Any other make target works too (./make.sh check, ./make.sh clean, ...).
set -eu
cd "$(dirname "$0")"
bash .ci/install-deps
exec make "$@"
