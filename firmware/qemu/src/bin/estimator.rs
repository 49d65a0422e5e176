//! thermatt's real pipeline on QEMU's mps2-an386 (Cortex-M4F): six emulated MAX31856 chips replaying the six
//! plates of a case-2 pass window, the real driver, the acquisition layer (µs clock) and the end-to-end
//! `thermatt::estimator::Estimator<f32, _>`, one `estimate …` line per attitude estimate with its instruction
//! count; then a semihosting exit status (0 = pass).
//!
//! A separate binary from `thermatt-qemu` because it does not fit that binary's budgets yet (flash, stack, warm
//! estimate instructions: `docs/PERFORMANCE.md`); `firmware/check.sh` runs it, checks its output against the host
//! and the truth, and reports its sizes.
//!
//! Measurements printed for `firmware/check-budget.py`:
//! * instruction counts: under `qemu-system-arm -icount shift=0` every instruction advances virtual time by
//!   1 ns, and SysTick (processor clock, 25 MHz on this board) advances one count per 40 ns of virtual time, so
//!   counts × 40 = instructions (±40). `calibration` lines check this on a loop of known length.
//! * stack high-water mark: the unused stack is painted before anything runs and scanned at the end.
#![no_std]
#![no_main]

use core::fmt::Write as _;
use core::mem::MaybeUninit;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hio};
use thermatt::estimator::Channel;
use thermatt_firmware::demo::{self, ChannelSlots, FwEstimator};

/// Paint word for the stack high-water mark.
const PAINT: u32 = 0xA5A5_5A5A;
/// SysTick reload (24-bit maximum).
const RELOAD: u32 = 0x00FF_FFFF;
/// Virtual nanoseconds (= instructions under `-icount shift=0`) per SysTick count: the AN386's 25 MHz clock.
const NS_PER_TICK: u64 = 40;

static WRAPS: AtomicU32 = AtomicU32::new(0);

/// Big state lives in static storage: the estimator's six channel slots (≈ 10 KB; the estimator itself, a few
/// hundred bytes, is on the stack). Uninitialised (in .bss, so no initial image in flash); `main` writes `None`
/// into each slot before use.
static mut SLOTS: MaybeUninit<ChannelSlots> = MaybeUninit::uninit();
/// The estimator (provider, configuration, RNG, warm start; ≈ 400 B), also static so that the stack holds only
/// the work of the run.
static mut ESTIMATOR: MaybeUninit<FwEstimator<'static>> = MaybeUninit::uninit();

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// SysTick counts since start (monotonic across wraps).
fn ticks() -> u64 {
    loop {
        let w0 = WRAPS.load(Ordering::Acquire);
        let cur = cortex_m::peripheral::SYST::get_current();
        let w1 = WRAPS.load(Ordering::Acquire);
        // A wrap between the loads (or a pending one) would make the value ambiguous: retry.
        if w0 == w1 && !cortex_m::peripheral::SCB::is_pendst_pending() {
            return u64::from(w0) * u64::from(RELOAD + 1) + u64::from(RELOAD - cur);
        }
        cortex_m::asm::nop();
    }
}

/// Instructions spent in `f` (virtual ns under `-icount shift=0`).
fn instructions<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let t0 = ticks();
    let r = f();
    (r, (ticks() - t0) * NS_PER_TICK)
}

extern "C" {
    static mut __sheap: u32;
    static mut _stack_start: u32;
}

/// Paints from the end of the static data up to 256 bytes below the current stack pointer.
fn paint_stack() {
    let bottom = core::ptr::addr_of_mut!(__sheap);
    let sp = cortex_m::register::msp::read() as *mut u32;
    let mut p = bottom;
    // SAFETY: [__sheap, sp − 256) is RAM that nothing uses yet: below the live stack, above the statics.
    unsafe {
        let limit = sp.sub(64);
        while p < limit {
            p.write_volatile(PAINT);
            p = p.add(1);
        }
    }
}

/// Bytes of stack ever used: from the stack top down to the lowest overwritten paint word.
fn stack_high_water() -> (usize, usize) {
    let bottom = core::ptr::addr_of_mut!(__sheap);
    let top = core::ptr::addr_of_mut!(_stack_start);
    let mut p = bottom;
    // SAFETY: reads within [__sheap, _stack_start), RAM owned by this program.
    unsafe {
        while p < top && p.read_volatile() == PAINT {
            p = p.add(1);
        }
    }
    (top as usize - p as usize, top as usize - bottom as usize)
}

/// Largest per-phase high-water mark so far (bytes).
static PEAK: AtomicU32 = AtomicU32::new(0);

/// Prints the stack high-water mark of the phase that just ended, then repaints for the next phase.
fn mark(out: &mut hio::HostStream, phase: &str) {
    let (used, _) = stack_high_water();
    PEAK.fetch_max(used as u32, Ordering::Relaxed);
    let _ = writeln!(out, "stack_phase phase={phase} used_bytes={used}");
    paint_stack();
}

/// A line buffer for semihosting output.
struct Line(heapless::String<256>);

impl Line {
    fn new() -> Self {
        Line(heapless::String::new())
    }

    fn emit(&mut self, out: &mut hio::HostStream) {
        let _ = self.0.push('\n');
        let _ = out.write_str(&self.0);
        self.0.clear();
    }
}

impl core::fmt::Write for Line {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        self.0.push_str(s).map_err(|_| core::fmt::Error)
    }
}

fn fail(out: &mut hio::HostStream, what: &dyn core::fmt::Display) -> ! {
    let _ = writeln!(out, "result fail: {what}");
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

#[entry]
fn main() -> ! {
    paint_stack();
    let Ok(mut out) = hio::hstdout() else {
        debug::exit(debug::EXIT_FAILURE);
        #[allow(clippy::empty_loop)]
        loop {}
    };
    let Some(mut cp) = cortex_m::Peripherals::take() else {
        fail(&mut out, &"peripherals taken");
    };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(RELOAD);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();
    // The counter starts at 0 and loads RELOAD on its first tick; count from there.
    while cortex_m::peripheral::SYST::get_current() == 0 {}
    let mut line = Line::new();

    // Calibration: a loop of exactly 2 instructions per iteration (subs + bne).
    for n in [1_000_000u32, 10_000_000] {
        let ((), insn) = instructions(|| unsafe {
            // SAFETY: register-only loop.
            core::arch::asm!("1:", "subs {0}, {0}, #1", "bne 1b", inout(reg) n => _, options(nomem, nostack));
        });
        let _ = write!(
            line,
            "calibration loop_instructions={} measured={}",
            2 * u64::from(n),
            insn
        );
        line.emit(&mut out);
    }

    mark(&mut out, "start");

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
    phase_estimator(&mut out, &mut line, slots, est);
    mark(&mut out, "estimator");

    let (_, size) = stack_high_water();
    let used = PEAK.load(Ordering::Relaxed);
    let _ = write!(
        line,
        "stack used_bytes={used} region_bytes={size} estimator_bytes={} slots_bytes={}",
        core::mem::size_of::<FwEstimator<'static>>(),
        core::mem::size_of::<ChannelSlots>()
    );
    line.emit(&mut out);
    let _ = writeln!(out, "result ok");
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// The real pipeline: emulated MAX31856 chips → driver → acquisition → `Estimator<f32>`, one line per estimate
/// with its instruction count.
#[inline(never)]
fn phase_estimator(
    out: &mut hio::HostStream,
    line: &mut Line,
    slots: &'static mut ChannelSlots,
    slot: &'static mut MaybeUninit<FwEstimator<'static>>,
) {
    let est = match demo::case2_estimator(slots) {
        Ok(est) => slot.write(est),
        Err(e) => fail(out, &e),
    };
    mark(out, "estimator_init");
    let mut counter = || ticks() * NS_PER_TICK;
    let (summary, insn) = instructions(|| {
        let mut print = |e: &demo::EstimateEvent| print_estimate(out, e);
        demo::run_estimator(est, &mut counter, &mut print)
    });
    let summary = match summary {
        Ok(s) => s,
        Err(e) => fail(out, &e),
    };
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

/// Prints one estimate line. Not inlined, so that the formatting's stack frames are never live at the same time
/// as the estimate's.
#[inline(never)]
fn print_estimate(out: &mut hio::HostStream, e: &demo::EstimateEvent) {
    let mut l = Line::new();
    let _ = demo::write_estimate_line(&mut l, e);
    let _ = write!(l, " instructions={}", e.instructions);
    l.emit(out);
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    if let Ok(mut out) = hio::hstdout() {
        let _ = writeln!(out, "result fail: panic: {info}");
    }
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}
