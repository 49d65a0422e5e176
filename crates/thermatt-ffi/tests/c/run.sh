#!/usr/bin/env bash
# The C side of the FFI tests (issue 8). Run from anywhere; CI runs it from .ci/test.
#  1. the committed header equals a fresh cbindgen run;
#  2. the C tests, built with -std=c99 -Wall -Wextra -Werror -pedantic -fsanitize=address,undefined, pass;
#  3. the same tests without sanitizers pass under valgrind with no errors or leaks;
#  4. the thumbv7em archive exports exactly the documented symbols (symbols.txt), and links into a minimal C main
#     built by arm-none-eabi-gcc for the Cortex-M4F.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
crate=$(cd "$here/../.." && pwd)
root=$(cd "$crate/../.." && pwd)
cd "$root"
target=${CARGO_TARGET_DIR:-$root/target}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

echo "-- header is up to date"
cbindgen --quiet --config "$crate/cbindgen.toml" --crate thermatt-ffi --output "$out/thermatt.h" "$crate"
diff -u "$crate/include/thermatt.h" "$out/thermatt.h"

echo "-- host static library"
cargo build -q -p thermatt-ffi --release --locked
libs=$(cargo rustc -q -p thermatt-ffi --release --locked --lib --crate-type staticlib -- --print native-static-libs 2>&1 \
    | sed -n 's/^note: native-static-libs: //p' | tail -n 1)
lib="$target/release/libthermatt_ffi.a"
cflags=(-std=c99 -Wall -Wextra -Werror -pedantic -I "$crate/include")

echo "-- the case-2 pass for the temperature-pipeline test (thermatt simulate-pass)"
cargo run -q --release --locked -p thermatt-cli -- simulate-pass fixtures/passes/case2-orbit.toml --output "$out/pass" \
    >/dev/null

for t in test_thermatt test_pipeline; do
    echo "-- $t with ASan and UBSan (link: $libs)"
    gcc "${cflags[@]}" -g -fsanitize=address,undefined -fno-omit-frame-pointer "$here/$t.c" "$lib" $libs -lm \
        -o "$out/${t}_sanitized"
    "$out/${t}_sanitized" "$out/pass"
    echo "-- $t under valgrind"
    gcc "${cflags[@]}" -g -O1 "$here/$t.c" "$lib" $libs -lm -o "$out/${t}_plain"
    valgrind --quiet --error-exitcode=3 --leak-check=full --errors-for-leak-kinds=all "$out/${t}_plain" "$out/pass" \
        >/dev/null
done

echo "-- thumbv7em archive: exported symbols and a Cortex-M4F link"
cargo build -q -p thermatt-ffi --release --locked --target thumbv7em-none-eabihf --no-default-features \
    --features panic-handler
arm_lib="$target/thumbv7em-none-eabihf/release/libthermatt_ffi.a"
arm-none-eabi-nm --defined-only --extern-only "$arm_lib" 2>/dev/null | awk '$2 == "T" && $3 ~ /^thermatt_/ {print $3}' \
    | sort -u > "$out/exported.txt"
diff -u "$crate/symbols.txt" "$out/exported.txt"
arm-none-eabi-gcc -std=c99 -Wall -Wextra -Werror -pedantic -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
    -I "$crate/include" --specs=nosys.specs -Wl,--gc-sections "$here/arm_link_main.c" "$arm_lib" -lm -o "$out/arm_link.elf"
arm-none-eabi-size "$out/arm_link.elf"
echo "-- FFI C checks passed"
