//! The runtime scaffolding shared by the QEMU binaries (`thermatt-qemu`, `thermatt-qemu-estimator`,
//! `thermatt-qemu-policy`): the instruction counter, the painted stack, semihosting output and the panic handler.
//!
//! * Instruction counts: under `qemu-system-arm -icount shift=0` every instruction advances virtual time by 1 ns,
//!   and SysTick (processor clock, 25 MHz on this board) advances one count per 40 ns of virtual time, so
//!   counts × 40 = instructions (±40). [`calibrate`] checks this on a loop of known length.
//! * Stack high-water mark: the unused stack is painted before anything runs ([`paint_stack`]), and each phase's
//!   mark is read and repainted by [`mark`]; [`peak`] is the largest.

// Each binary uses a subset of these helpers.
#![allow(dead_code)]

use core::fmt::Write as _;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::exception;
use cortex_m_semihosting::{debug, hio};

/// Paint word for the stack high-water mark.
const PAINT: u32 = 0xA5A5_5A5A;
/// SysTick reload (24-bit maximum).
const RELOAD: u32 = 0x00FF_FFFF;
/// Virtual nanoseconds (= instructions under `-icount shift=0`) per SysTick count: the AN386's 25 MHz clock.
pub const NS_PER_TICK: u64 = 40;

static WRAPS: AtomicU32 = AtomicU32::new(0);
/// Largest per-phase high-water mark so far (bytes).
static PEAK: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// SysTick counts since start (monotonic across wraps).
pub fn ticks() -> u64 {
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
pub fn instructions<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let t0 = ticks();
    let r = f();
    (r, (ticks() - t0) * NS_PER_TICK)
}

extern "C" {
    static mut __sheap: u32;
    static mut _stack_start: u32;
}

/// The painted (measured) part of the stack: at most this far below its top (bytes), so that repainting after
/// every estimate stays cheap; far more than any run here uses.
const PAINT_SPAN_BYTES: usize = 256 * 1024;

/// The lowest painted word: the end of the static data, or [`PAINT_SPAN_BYTES`] below the stack top.
fn paint_bottom() -> *mut u32 {
    let sheap = core::ptr::addr_of_mut!(__sheap);
    let top = core::ptr::addr_of_mut!(_stack_start);
    if (top as usize).saturating_sub(sheap as usize) > PAINT_SPAN_BYTES {
        top.wrapping_byte_sub(PAINT_SPAN_BYTES)
    } else {
        sheap
    }
}

/// Paints from [`paint_bottom`] up to 256 bytes below the current stack pointer.
pub fn paint_stack() {
    let bottom = paint_bottom();
    let sp = cortex_m::register::msp::read() as *mut u32;
    let mut p = bottom;
    // SAFETY: [bottom, sp − 256) is RAM that nothing uses yet: below the live stack, above the statics.
    unsafe {
        let limit = sp.sub(64);
        while p < limit {
            p.write_volatile(PAINT);
            p = p.add(1);
        }
    }
}

/// Bytes of stack ever used (from the stack top down to the lowest overwritten paint word) and the size of the
/// measured region.
pub fn stack_high_water() -> (usize, usize) {
    let bottom = paint_bottom();
    let top = core::ptr::addr_of_mut!(_stack_start);
    let mut p = bottom;
    // SAFETY: reads within [bottom, _stack_start), RAM owned by this program.
    unsafe {
        while p < top && p.read_volatile() == PAINT {
            p = p.add(1);
        }
    }
    (top as usize - p as usize, top as usize - bottom as usize)
}

/// Prints the stack high-water mark of the phase that just ended, then repaints for the next phase.
pub fn mark(out: &mut hio::HostStream, phase: &str) {
    let (used, _) = stack_high_water();
    PEAK.fetch_max(used as u32, Ordering::Relaxed);
    let _ = writeln!(out, "stack_phase phase={phase} used_bytes={used}");
    paint_stack();
}

/// The high-water mark since the last repaint (bytes), folded into [`peak`]; then repaints. For marks inside a
/// phase (e.g. after each estimate), printed by the caller.
pub fn take_high_water() -> usize {
    let (used, _) = stack_high_water();
    PEAK.fetch_max(used as u32, Ordering::Relaxed);
    paint_stack();
    used
}

/// The largest per-phase high-water mark so far (bytes).
pub fn peak() -> u32 {
    PEAK.load(Ordering::Relaxed)
}

/// A line buffer for semihosting output.
pub struct Line(heapless::String<384>);

impl Line {
    /// An empty line.
    pub fn new() -> Self {
        Line(heapless::String::new())
    }

    /// Writes the line and a newline to `out`, then clears it.
    pub fn emit(&mut self, out: &mut hio::HostStream) {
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

/// Prints `result fail: …` and exits QEMU with a failure status.
pub fn fail(out: &mut hio::HostStream, what: &dyn core::fmt::Display) -> ! {
    let _ = writeln!(out, "result fail: {what}");
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// Prints `result ok` and exits QEMU with a success status.
pub fn pass(out: &mut hio::HostStream) -> ! {
    let _ = writeln!(out, "result ok");
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// Paints the stack, opens semihosting output and starts SysTick from its reload value; the entry of every
/// binary.
pub fn start() -> hio::HostStream {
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
    out
}

/// Checks the instruction counter on a loop of exactly 2 instructions per iteration (subs + bne) and prints
/// `calibration …` lines.
pub fn calibrate(out: &mut hio::HostStream, line: &mut Line) {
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
        line.emit(out);
    }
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
