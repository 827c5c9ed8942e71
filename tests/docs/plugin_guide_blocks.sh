#!/usr/bin/env bash
# docs/plugin-guide.md, taken literally: its ```cpp blocks, in order, are the plugin's one
# source file and its ```cmake block is the plugin's CMakeLists.txt. Build them against this
# build installed into a temporary prefix, with the guide's own commands and -Werror, and
# check that the plugin loads, passes `pelton selftest` and runs a scene. A block that does
# not compile as shown, or a solver in the guide that breaks the contract, fails here.
set -euo pipefail
build=$(cd "$1" && pwd)
guide=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "plugin guide: FAILED: $*" >&2; exit 1; }

# Fenced blocks by language; any other fenced language is a block this test would skip.
extract() {  # language -> stdout
  awk -v lang="$1" '
    /^```/ { if (in_block) { in_block = 0; next }
             tag = substr($0, 4); in_block = 1; take = (tag == lang); n += take; next }
    in_block && take { print }
    END { if (n == 0) exit 3 }' "$guide"
}
other=$(grep -E '^```[a-z]+' "$guide" | grep -vE '^```(cpp|cmake)$' || true)
[ -z "$other" ] || fail "fenced blocks in a language this test does not build: $other (use cpp or cmake, or indent shell commands)"
mkdir -p "$work/src"
extract cpp > "$work/src/my_solver.cpp" || fail "no cpp block in $guide"
extract cmake > "$work/src/CMakeLists.txt" || fail "no cmake block in $guide"
# The guide's CMake builds my_solver.cpp; warnings are errors, as in the template.
grep -q 'SOURCES my_solver.cpp' "$work/src/CMakeLists.txt" || fail "the cmake block does not build my_solver.cpp"
echo 'target_compile_options(my_plugin PRIVATE -Wall -Wextra -Werror)' >> "$work/src/CMakeLists.txt"

cmake --install "$build" --prefix "$work/pelton" >/dev/null
# The guide's build command (no build type: the package picks Pelton's).
cmake -S "$work/src" -B "$work/src/build" -DCMAKE_PREFIX_PATH="$work/pelton" >/dev/null
cmake --build "$work/src/build" || fail "the guide's code does not build as shown (above)"

export PELTON_PLUGIN_PATH="$work/src/build/plugins"
pelton="$work/pelton/bin/pelton"
name=$(sed -n 's/.*COMPONENTS riemann\/\([a-z0-9-]*\).*/\1/p' "$work/src/CMakeLists.txt")
[ -n "$name" ] || fail "no riemann component in the cmake block"
"$pelton" plugins "$name"
"$pelton" selftest "$name" || fail "the guide's solver fails pelton selftest"
"$pelton" --log-level warn run "$work/pelton/share/pelton/scenes/shock_tube_sph.toml" --set "domains.sph.riemann.type=$name" \
  --output "$work/run" --no-progress || fail "the guide's solver does not run the shock tube"
plugin=$(sed -n 's/.*PLUGIN \([A-Za-z0-9_.-]*\) .*/\1/p' "$work/src/CMakeLists.txt")
grep -q "\"$plugin\"" "$work/run/summary.json" || fail "summary.json does not list the plugin '$plugin' as loaded"
echo "plugin guide: $(grep -c '^```cpp$' "$guide") cpp and 1 cmake block built with -Werror; '$name' passed selftest and ran the shock tube"
