#!/usr/bin/env bash
# Build the C kernels with AddressSanitizer and UBSan into a temporary folder and run, against
# that build, the fixture checks (C path forced) and the hostile-argument tests
# (tests/core/test_kernel_hostile.py) plus the tests comparing the C path with numpy (the
# crossing test's and print readiness's hierarchy search among them).
#
# The working tree's own build is never touched: the sanitized .so sits in a copy of the
# meshcheck package that PYTHONPATH puts first. Any sanitizer report fails the run.
#
#   bash scripts/sanitize.sh            # from the repository root, in the project's venv
#   KEEP=1 bash scripts/sanitize.sh     # keep the temporary folder (its path is printed)
#   SOURCES=old/ bash scripts/sanitize.sh   # sanitize another version of core/ckernels/
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
python=${PYTHON:-python}
cc=${CC:-gcc}
sources=$(cd "${SOURCES:-$root/meshcheck/core/ckernels}" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/meshcheck-sanitize.XXXXXX")
if [ "${KEEP:-0}" = 1 ]; then
    echo "sanitize: keeping $work"
else
    trap 'rm -rf "$work"' EXIT
fi

include=$("$python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
suffix=$("$python" -c 'import sysconfig; print(sysconfig.get_config_var("EXT_SUFFIX"))')

# a copy of the package without any built extension, the sanitized one built into it
mkdir -p "$work/src"
cp -r "$root/meshcheck" "$work/src/meshcheck"
find "$work/src/meshcheck" \( -name '*.so' -o -name '__pycache__' \) -prune -exec rm -rf {} +
echo "sanitize: building _ckernels with $cc -fsanitize=address,undefined"
# float-cast-overflow (NaN or out-of-range float to int) is not part of gcc's "undefined"
"$cc" -shared -fPIC -O1 -g -fno-omit-frame-pointer -ffp-contract=off \
    -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all \
    -I"$include" -I"$sources" "$sources"/*.c -o "$work/src/meshcheck/core/_ckernels$suffix"

libasan=$("$cc" -print-file-name=libasan.so)
libubsan=$("$cc" -print-file-name=libubsan.so)
if [ ! -e "$libasan" ] || [ ! -e "$libubsan" ]; then
    echo "sanitize: $cc has no libasan/libubsan (Debian: apt-get install libasan8 libubsan1)" >&2
    exit 2
fi

# python itself is not instrumented: the runtime must load first (LD_PRELOAD); leaks of the
# interpreter are not ours; allocator_may_return_null: a refused huge allocation is the
# MemoryError the hostile tests expect, not a sanitizer abort
export LD_PRELOAD="$libasan:$libubsan"
export ASAN_OPTIONS="detect_leaks=0:allocator_may_return_null=1:abort_on_error=1:halt_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export PYTHONPATH="$work/src:$root${PYTHONPATH:+:$PYTHONPATH}"
export MESHCHECK_KERNELS=c MESHCHECK_REQUIRE_C=1 PYTHONDONTWRITEBYTECODE=1
cd "$work"

built=$("$python" -c 'import meshcheck.core._ckernels as c; print(c.__file__)')
case "$built" in
"$work"/*) echo "sanitize: importing $built" ;;
*)
    echo "sanitize: imported $built, not the sanitized build" >&2
    exit 2
    ;;
esac

echo "sanitize: meshcheck check --printer resin fixtures/ (C kernels forced)"
set +e
"$python" -m meshcheck check --no-cache --format json --printer resin "$root/fixtures" >"$work/check.json" 2>"$work/check.err"
status=$?
set -e
# exit codes 0-2 are verdicts on the files; anything else (a signal, a sanitizer abort) is not
if [ "$status" -gt 2 ] || grep -q "Sanitizer\|runtime error" "$work/check.err"; then
    cat "$work/check.err" >&2
    echo "sanitize: the fixture check failed (exit $status)" >&2
    exit 1
fi
echo "sanitize: fixtures checked (exit $status, a verdict)"

echo "sanitize: pytest (hostile arguments, C against numpy)"
# the hostile tests' children inherit LD_PRELOAD and the options, so a report in any of them
# kills that child and fails its test. Left out: the memory-limit test (ASan reserves terabytes
# of shadow address space, which no address-space limit admits).
"$python" -m pytest -q -p no:cacheprovider --rootdir "$root" -c "$root/pyproject.toml" \
    "$root/tests/core/test_kernel_hostile.py" "$root/tests/core/test_kernels.py" \
    "$root/tests/core/test_self_intersections.py" "$root/tests/core/test_printability.py" \
    -k "not test_a_big_file_under_a_memory_limit_fails_cleanly"
echo "sanitize: clean"
