#!/usr/bin/env bash
# Builds the fuzz targets and runs each for SECONDS (default 60), one after the other, printing libFuzzer's final
# statistics: executions (stat::number_of_executed_units), coverage (cov: edges, ft: features) and corpus size.
#
#   crates/thermatt-fuzz/run.sh [SECONDS] [TARGET...]
#
# Needs cargo-fuzz (`cargo install cargo-fuzz --locked`). cargo-fuzz passes nightly-only rustc flags
# (-Zsanitizer, coverage instrumentation); on a stable toolchain RUSTC_BOOTSTRAP=1 allows them, and AddressSanitizer
# uses the stable rust-std's asan runtime. Set FUZZ_SANITIZER=none to build without it. The committed seeds in
# corpus/<target>/ are read only; what the fuzzer adds goes to $FUZZ_WORK/<target> (default
# $CARGO_TARGET_DIR/fuzz-corpus, or target/fuzz-corpus here), and crashes to artifacts/<target>/ (not committed).
# Exit status: non-zero when a target crashed, leaked, timed out or failed to build.
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(parse_scenario parse_pass parse_csv ffi attitude inverse)
fi
export RUSTC_BOOTSTRAP=1
sanitizer="${FUZZ_SANITIZER:-address}"
work="${FUZZ_WORK:-${CARGO_TARGET_DIR:-$PWD/target}/fuzz-corpus}"

echo "== building ${#targets[@]} fuzz targets (sanitizer: $sanitizer)"
cargo fuzz build --fuzz-dir . --sanitizer "$sanitizer"

summary=()
status=0
for t in "${targets[@]}"; do
    mkdir -p "$work/$t" "corpus/$t" "artifacts/$t"
    dict=()
    case "$t" in parse_scenario | parse_pass) dict=(-dict=toml.dict) ;; esac
    log="$work/$t.log"
    echo "== $t: ${seconds} s"
    # -rss_limit_mb: the estimator's fixed buffers are large but bounded; 2 GB catches a runaway allocation.
    # -timeout: one input must finish in 10 s (the harness bounds its restarts and samples).
    if cargo fuzz run --fuzz-dir . --sanitizer "$sanitizer" "$t" "$work/$t" "corpus/$t" -- \
        -max_total_time="$seconds" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
        "${dict[@]}" >"$log" 2>&1; then
        result=ok
    else
        result=FAILED
        status=1
        tail -n 60 "$log"
    fi
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || echo '?')
    final=$(grep -E '^#[0-9]+[[:space:]]+(DONE|INITED|REDUCE|NEW|pulse)' "$log" | tail -1 || true)
    cov=$(echo "$final" | grep -o 'cov: [0-9]*' | grep -o '[0-9]*' || echo '?')
    ft=$(echo "$final" | grep -o 'ft: [0-9]*' | grep -o '[0-9]*' || echo '?')
    corp=$(echo "$final" | grep -o 'corp: [0-9]*' | grep -o '[0-9]*' || echo '?')
    line=$(printf '%-15s %-6s executions %10s  cov %6s  ft %7s  corpus %5s' "$t" "$result" "$execs" "$cov" "$ft" "$corp")
    echo "$line"
    summary+=("$line")
done
echo
echo "== fuzzing summary (${seconds} s per target)"
printf '%s\n' "${summary[@]}"
exit $status
