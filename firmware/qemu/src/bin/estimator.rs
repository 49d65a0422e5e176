//! thermatt's real pipeline on QEMU's mps2-an386 (Cortex-M4F): six emulated MAX31856 chips replaying the six
//! plates of a case-2 pass window, the real driver, the acquisition layer (µs clock) and the end-to-end
//! `thermatt::estimator::Estimator<f32, _>`, one `estimate …` line per attitude estimate with its instruction
//! count; then a semihosting exit status (0 = pass).
//!
//! This is the firmware whose resources `firmware/budget.toml` bounds: `firmware/check.sh` runs it, checks its
//! output against the host f32 run and the pass truth, and checks its flash, static RAM, painted stack and
//! warm-estimate instructions (`firmware/check-budget.py`). It is built with the core's `tle` and `smart-policy`
//! features off (Kepler orbit, `attitude::solve_faithful`), the compact flux context, six channel slots in static
//! storage and no random restarts in a warm estimate.
//!
//! Measurements printed for `firmware/check-budget.py` (instruction counts and the painted stack): see `rt.rs`.
#![no_std]
#![no_main]

#[path = "../rt.rs"]
mod rt;

use core::fmt::Write as _;
use core::mem::MaybeUninit;

use cortex_m_rt::entry;
use cortex_m_semihosting::hio;
use thermatt::estimator::Channel;
use thermatt_firmware::demo::{self, ChannelSlots, FwEstimator};

/// Big state lives in static storage: the estimator's six channel slots (≈ 10 KB; the estimator itself, a few
/// hundred bytes, is on the stack). Uninitialised (in .bss, so no initial image in flash); `main` writes `None`
/// into each slot before use.
static mut SLOTS: MaybeUninit<ChannelSlots> = MaybeUninit::uninit();
/// The estimator (provider, configuration, RNG, warm start; ≈ 400 B), also static so that the stack holds only
/// the work of the run.
static mut ESTIMATOR: MaybeUninit<FwEstimator<'static>> = MaybeUninit::uninit();
/// The latest estimate (≈ 0.8 KB): where a flight application keeps its result, in static RAM, not on the stack
/// (uninitialised, in .bss; written before use).
static mut EVENT: MaybeUninit<demo::EstimateEvent> = MaybeUninit::uninit();

#[entry]
fn main() -> ! {
    let mut out = rt::start();
    calibrate(&mut out);

    rt::mark(&mut out, "start");

    // SAFETY: the only reference to SLOTS, taken once here (no interrupt handler touches it); every element is
    // initialised (to None, one slot at a time, so no temporary array) before the reference is formed.
    let slots = unsafe {
        let p = core::ptr::addr_of_mut!(SLOTS).cast::<Option<Channel<f32>>>();
        for i in 0..demo::CHANNELS {
            p.add(i).write(None);
        }
        &mut *core::ptr::addr_of_mut!(SLOTS).cast::<ChannelSlots>()
    };
    // SAFETY: the only reference to ESTIMATOR, taken once here; a `MaybeUninit` needs no initialisation.
    let est = unsafe { &mut *core::ptr::addr_of_mut!(ESTIMATOR) };
    phase_estimator(&mut out, slots, est);
    rt::mark(&mut out, "estimator");

    print_stack(&mut out);
    rt::pass(&mut out)
}

/// The instruction counter's calibration lines. Not inlined, and the line buffer lives here: the measurement
/// scaffolding adds nothing to the stack during the pipeline run.
#[inline(never)]
fn calibrate(out: &mut hio::HostStream) {
    let mut line = rt::Line::new();
    rt::calibrate(out, &mut line);
}

/// The painted stack's high-water mark (see `rt.rs`). Not inlined (its line buffer lives here).
#[inline(never)]
fn print_stack(out: &mut hio::HostStream) {
    let mut line = rt::Line::new();
    let (_, size) = rt::stack_high_water();
    let used = rt::peak();
    let _ = write!(
        line,
        "stack used_bytes={used} region_bytes={size} estimator_bytes={} slots_bytes={}",
        core::mem::size_of::<FwEstimator<'static>>(),
        core::mem::size_of::<ChannelSlots>()
    );
    line.emit(out);
}

/// The real pipeline: emulated MAX31856 chips → driver → acquisition → `Estimator<f32>`, one line per estimate
/// with its instruction count.
#[inline(never)]
fn phase_estimator(
    out: &mut hio::HostStream,
    slots: &'static mut ChannelSlots,
    slot: &'static mut MaybeUninit<FwEstimator<'static>>,
) {
    let est = init_estimator(out, slots, slot);
    rt::mark(out, "estimator_init");
    let mut counter = || rt::ticks() * rt::NS_PER_TICK;
    let (summary, insn) = rt::instructions(|| {
        let mut print = |e: &demo::EstimateEvent| print_estimate(out, e);
        // SAFETY: the only reference to EVENT, taken once here (no interrupt handler touches it).
        let event = unsafe { &mut *core::ptr::addr_of_mut!(EVENT) }.write(demo::EstimateEvent::EMPTY);
        demo::run_estimator(est, event, &mut counter, &mut print)
    });
    match summary {
        Ok(s) => print_summary(out, &s, insn),
        Err(e) => rt::fail(out, &e.kind()),
    }
}

/// The run's summary line. Not inlined (its line buffer lives here, not in the run's frames).
#[inline(never)]
fn print_summary(out: &mut hio::HostStream, summary: &demo::EstimatorSummary, insn: u64) {
    let mut line = rt::Line::new();
    let _ = write!(
        line,
        "estimator_summary rounds={} missed={} samples={} errors={} rejected={} estimates={} failed={} instructions={}",
        summary.rounds,
        summary.missed,
        summary.samples,
        summary.channel_errors,
        summary.rejected,
        summary.estimates,
        summary.failed,
        insn
    );
    line.emit(out);
}

/// Builds the estimator into its static slot. Not inlined, so that the construction's result (the estimator by
/// value, ≈ 0.5 KB) is off the stack during the run.
#[inline(never)]
fn init_estimator(
    out: &mut hio::HostStream,
    slots: &'static mut ChannelSlots,
    slot: &'static mut MaybeUninit<FwEstimator<'static>>,
) -> &'static mut FwEstimator<'static> {
    match demo::case2_estimator(slots) {
        Ok(est) => slot.write(est),
        Err(e) => rt::fail(out, &e.kind()),
    }
}

/// Prints one estimate line. Not inlined, so that the formatting's stack frames are never live at the same time
/// as the estimate's.
#[inline(never)]
fn print_estimate(out: &mut hio::HostStream, e: &demo::EstimateEvent) {
    let mut l = rt::Line::new();
    let _ = demo::write_estimate_line(&mut l, e);
    // The stack of this estimate (and of the acquisition rounds since the previous one): after the
    // instructions, so that the host comparison leaves both out.
    let _ = write!(
        l,
        " instructions={} stack_bytes={}",
        e.instructions,
        rt::take_high_water()
    );
    l.emit(out);
}
