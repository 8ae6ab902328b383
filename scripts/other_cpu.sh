#!/usr/bin/env bash
# Runs a suite twice, natively and on an emulated processor with other vector instructions
# (qemu-x86_64 -cpu EPYC-Rome: AVX2, no AVX-512), each from its own empty cache, and
# compares the two runs: what `bench compare` says when a user's machine is not the one the
# baseline came from. Emulation is slow (about 100 times): use a small suite, e.g. smoke with
# one feature type, and --repeats to set how many networks each side trains.
#
#   scripts/other_cpu.sh SUITE.toml [REPEATS_EMULATED]      (needs Debian's qemu-user)
set -euo pipefail
suite="$1"
repeats="${2:-3}"
bench="$(dirname "$0")/../target/release/bench"
command -v qemu-x86_64 >/dev/null || { echo "other_cpu: install qemu-user (apt-get install qemu-user)"; exit 1; }
work="$(mktemp -d)"
name="$(sed -n 's/^name = "\(.*\)"$/\1/p' "$suite" | head -1)"
echo "other_cpu: native run in $work/native"
LOCBENCH_CACHE="$work/native-cache" "$bench" --quiet run "$suite" --reports "$work/native" > "$work/native.log" 2>&1
echo "other_cpu: emulated EPYC Rome run in $work/emulated (slow)"
LOCBENCH_CACHE="$work/emulated-cache" qemu-x86_64 -cpu EPYC-Rome "$bench" --quiet run "$suite" \
  --repeats "$repeats" --reports "$work/emulated" > "$work/emulated.log" 2>&1
"$bench" compare "$work/native/$name/results.json" "$work/emulated/$name/results.json"
