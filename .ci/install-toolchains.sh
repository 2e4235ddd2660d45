#!/usr/bin/env bash
# Install the C toolchains used by kinegen's C tests and firmware cross-checks.
# Non-interactive and idempotent: a tool already found by `command -v` is skipped.
# If another apt/dpkg run holds the lock, apt waits for it (DPkg::Lock::Timeout).
set -euo pipefail

export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
APT_OPTS=(-y -q -o DPkg::Lock::Timeout=600 --no-install-recommends)

pkgs=()
need() { # need <command-or-path> <package>
    if [ -e "$1" ] || command -v "$1" >/dev/null 2>&1; then
        echo "have $1"
    else
        pkgs+=("$2")
    fi
}

need gcc gcc
need clang clang
need make make
need arm-none-eabi-gcc gcc-arm-none-eabi
need /usr/lib/arm-none-eabi/newlib/libc.a libnewlib-arm-none-eabi
need /usr/lib/llvm-14/lib/clang/14.0.6/lib/linux/libclang_rt.fuzzer-x86_64.a libclang-rt-14-dev
need valgrind valgrind
need cmake cmake
need qemu-system-arm qemu-system-arm  # tests/test_c_target.py (Cortex-M under qemu)

if [ "${#pkgs[@]}" -eq 0 ]; then
    echo "all toolchains present"
    exit 0
fi

$SUDO apt-get -o DPkg::Lock::Timeout=600 update -q
$SUDO apt-get install "${APT_OPTS[@]}" "${pkgs[@]}"
