#!/usr/bin/env bash
# Regenerate the lock requirements.txt from requirements.in, then check that
# every pinned version installs from wheels on each Python and machine the
# workspace supports: Debian 12 (Python 3.11) and Debian 13 (Python 3.13),
# x86_64 and aarch64. One universal resolution: where the two Pythons need
# different versions (contourpy dropped 3.11), the lock holds both, with markers.
#
#   scripts/lock.sh            regenerate (keeps every pin it can) and check
#   scripts/lock.sh --upgrade  move every package to its newest version
#   scripts/lock.sh --check    only check the lock as it is
#
# Needs uv (a dev dependency of the lock: .venv/bin/uv after `make setup`) and
# network access to PyPI.
set -euo pipefail
cd "$(dirname "$0")/.."

case "${1:-}" in
  ""|--upgrade|--check) ;;
  *) echo "lock: unknown option '$1': use none, --upgrade or --check" >&2; exit 2 ;;
esac
[ $# -le 1 ] || { echo "lock: one option at most, got: $*" >&2; exit 2; }

UV=${UV:-.venv/bin/uv}
[ -x "$UV" ] || UV=$(command -v uv) || {
  echo "lock: uv not found: run 'make setup' (it installs uv into .venv) or set UV=" >&2; exit 1; }

COMMAND="scripts/lock.sh (= uv pip compile requirements.in --universal --python-version 3.11 --generate-hashes -o requirements.txt)"
if [ "${1:-}" != "--check" ]; then
  "$UV" pip compile requirements.in --universal --python-version 3.11 --generate-hashes \
    --custom-compile-command "$COMMAND" --quiet ${1:+"$1"} -o requirements.txt
  echo "lock: requirements.txt written"
fi

# Resolve the lock itself for each target, from wheels only: a pinned version
# without a wheel there fails here, naming the package, not on a user's machine.
status=0
for python in 3.11 3.13; do
  for platform in x86_64-manylinux_2_36 aarch64-manylinux_2_36; do
    if "$UV" pip compile requirements.txt --python-version "$python" --python-platform "$platform" \
         --only-binary :all: --no-deps --quiet -o /dev/null 2>/tmp/lock_check.$$; then
      echo "lock: Python $python on $platform: every pinned version has a wheel"
    else
      echo "lock: Python $python on $platform: NOT installable:" >&2
      cat /tmp/lock_check.$$ >&2
      status=1
    fi
  done
done
rm -f /tmp/lock_check.$$
exit $status
