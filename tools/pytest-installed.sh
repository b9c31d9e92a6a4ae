#!/usr/bin/env bash
# The Python package as a user gets it (issue 36): build the wheel, install it into a fresh
# venv, and run the pytest suite from a temporary folder that holds a copy of the tests, of
# the CLI `cargo test` built, and of the user inputs the tests read (the public and digitized
# maps, EPA's list, the README) — never the bundled car, cycles or stand-in, which the package
# must carry itself. The clone is hidden by a mount namespace where the machine allows one.
#
# usage: tools/pytest-installed.sh PYTHON   (the interpreter whose pip builds the wheel)
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
python=${1:?usage: tools/pytest-installed.sh PYTHON}
work=$(mktemp -d "${TMPDIR:-/tmp}/evld-pytest.XXXXXX")
trap 'rm -rf "$work"' EXIT
"$python" -m pip wheel --quiet --no-deps --wheel-dir "$work/wheel" "$repo/crates/evld-py"
"$python" -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet numpy pandas pytest matplotlib "$work"/wheel/*.whl
run="$work/run"
mkdir -p "$run/data/motors" "$run/data/vehicles" "$run/bin"
cp -r "$repo/crates/evld-py/tests" "$run/tests"
cp -r "$repo/data/motors/public" "$repo/data/motors/digitized" "$run/data/motors/"
cp -r "$repo/data/vehicles/epa" "$run/data/vehicles/"
cp "$repo/README.md" "$run/"
cp "$repo/target/debug/evld" "$run/bin/evld"
cd "$run"
pytest=(env EVLD_TEST_ROOT="$run" EVLD_BIN="$run/bin/evld" EVLD_INSTALLED=1 MPLBACKEND=Agg
  "$work/venv/bin/python" -m pytest -q -p no:cacheprovider tests)
hide='mount -t tmpfs none "$0" && test ! -e "$0/Cargo.toml" && exec "$@"'
if unshare --mount sh -c 'mount -t tmpfs none /mnt' 2>/dev/null; then
  echo "tools/pytest-installed.sh: the clone $repo is hidden" >&2
  unshare --mount sh -c "$hide" "$repo" "${pytest[@]}"
else
  echo "tools/pytest-installed.sh: no mount namespace here: the clone stays reachable, the tests run outside it" >&2
  "${pytest[@]}"
fi
