#!/usr/bin/env bash
# The firmware's CI step: lint, host tests, build for the Cortex-M4F, run under QEMU (mps2-an386), compare the
# target's output with the host f32 run of the same code, and check the resource budget.
# Needs: rustup target thumbv7em-none-eabihf, qemu-system-arm, binutils-arm-none-eabi (for the size), python3.
set -euo pipefail
cd "$(dirname "$0")"
export CARGO_TERM_COLOR=never
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
# thermatt-qemu-faults at its CI size (1000 injections per level, all levels, seed 11): a campaign set in the
# environment (README, "Fault injection on the target") must not leak into CI.
unset THERMATT_FAULTS_INJECTIONS THERMATT_FAULTS_LEVELS THERMATT_FAULTS_SEED THERMATT_FAULTS_FIRST
HOST="$(rustc -vV | sed -n 's/^host: //p')"
step() { printf '\n== %s\n' "$*"; }

step "cargo fmt --check (firmware)"
cargo fmt --all -- --check
step "clippy, thumbv7em-none-eabihf, without and with defmt"
cargo clippy --workspace --locked -- -D warnings
cargo clippy -p thermatt-firmware --features defmt --locked -- -D warnings
cargo clippy -p thermatt-firmware --features emulator --locked -- -D warnings
step "host tests of the library ($HOST)"
cargo test -p thermatt-firmware --features emulator --target "$HOST" --locked
step "build the QEMU binaries (thermatt-qemu, -estimator, -policy, -confidence, -faults)"
cargo build -p thermatt-qemu --release --locked
BIN="$CARGO_TARGET_DIR/thumbv7em-none-eabihf/release"
qemu() {
    timeout 900 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -icount shift=0 \
        -semihosting-config enable=on,target=native -kernel "$BIN/$1" > "$CARGO_TARGET_DIR/$1.log"
}
step "the firmware under QEMU: emulated MAX31856 x6 -> driver -> acquisition -> Estimator<f32>"
qemu thermatt-qemu-estimator
EST_LOG="$CARGO_TARGET_DIR/thermatt-qemu-estimator.log"
echo "QEMU exited 0; $(grep -c '^estimate ' "$EST_LOG") attitude estimates"
THERMATT_QEMU_ESTIMATOR_LOG="$EST_LOG" cargo test -p thermatt-firmware --features emulator --target "$HOST" \
    --locked --test estimator -- --nocapture
step "the flux demo under QEMU (IHCP x6, the solver on dissertation cases) against the host f32 run and the truth"
qemu thermatt-qemu
LOG="$CARGO_TARGET_DIR/thermatt-qemu.log"
echo "QEMU exited 0; $(grep -c '^ihcp ' "$LOG") flux estimates, $(grep -c '^solve ' "$LOG") solutions"
THERMATT_QEMU_LOG="$LOG" cargo test -p thermatt-firmware --features emulator --target "$HOST" --locked \
    --test demo -- --nocapture qemu_output_matches_the_host_run
step "solver policies on the M4F (Smart against Faithful; a measurement, not held to the budget)"
qemu thermatt-qemu-policy
POLICY_LOG="$CARGO_TARGET_DIR/thermatt-qemu-policy.log"
step "issue-12 cost on the M4F (weighted snapshot, verdict, Huber, window fits; a measurement, not held to the budget)"
qemu thermatt-qemu-confidence
CONF_LOG="$CARGO_TARGET_DIR/thermatt-qemu-confidence.log"
grep '^cost ' "$CONF_LOG" | sed 's/ pitch=.* evals=/ evals=/'
THERMATT_QEMU_CONFIDENCE_LOG="$CONF_LOG" cargo test -p thermatt-firmware --features emulator --target "$HOST" \
    --locked --test confidence -- --nocapture
step "fault injection on the M4F (thermatt-qemu-faults: 1000 single-bit upsets per protection level; no -icount)"
# Without -icount for speed (≈ 140 injections/s on an idle core, ≈ 30 s for the three levels): the campaign
# counts outcomes, not instructions.
FAULTS_LOG="$CARGO_TARGET_DIR/thermatt-qemu-faults.log"
timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
    -semihosting-config enable=on,target=native -kernel "$BIN/thermatt-qemu-faults" > "$FAULTS_LOG"
grep '^faults ' "$FAULTS_LOG"
THERMATT_QEMU_FAULTS_LOG="$FAULTS_LOG" cargo test -p thermatt-firmware --features emulator --target "$HOST" \
    --locked --test faults -- --nocapture
step "resource budget"
python3 check-budget.py --estimator-elf "$BIN/thermatt-qemu-estimator" --estimator-log "$EST_LOG" \
    --elf "$BIN/thermatt-qemu" --log "$LOG" --policy-log "$POLICY_LOG"
