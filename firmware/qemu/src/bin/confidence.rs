//! The issue-12 cost on QEMU's mps2-an386 (Cortex-M4F), f32: instructions of the unweighted snapshot solve (the
//! baseline), the noise-weighted one with its bound and verdict, the bound and verdict alone (`qualify`), the
//! Huber-loss weighted solve, and, on a window pass, the unweighted `Smart` snapshot at its first epoch against
//! joint window fits over 1, 5 and 20 epochs; the scenario is `thermatt_firmware::cost`. One
//! `cost name=… instructions=…` line per measurement, then a semihosting exit status.
//!
//! A measurement only, not the firmware: the window fit's snapshot seeds use `Policy::Smart` (the initializer), so
//! this binary is not held to the flash budget. The inputs (6 696 B of window epochs, the 480 B case) live in
//! static storage. Measurements: see `rt.rs`.
#![no_std]
#![no_main]

#[path = "../rt.rs"]
mod rt;

use core::fmt::Write as _;
use core::mem::MaybeUninit;

use cortex_m_rt::entry;
use thermatt_firmware::cost::{self, Outcome, Snapshot, WindowPass, WINDOW_LENGTHS};
use thermatt_firmware::demo::SolveCase;

/// The snapshot case (≈ 500 B); `main` writes `None` before use.
static mut CASE: MaybeUninit<Option<SolveCase>> = MaybeUninit::uninit();
/// The window's inputs (6 696 B on thumbv7em); `main` writes `None` before use.
static mut PASS: MaybeUninit<Option<WindowPass>> = MaybeUninit::uninit();

fn emit(out: &mut cortex_m_semihosting::hio::HostStream, line: &mut rt::Line, name: &str, o: &Outcome, insn: u64) {
    if cost::write_outcome(line, name, o).is_err() || write!(line, " instructions={insn}").is_err() {
        rt::fail(out, &"line too long");
    }
    line.emit(out);
}

#[entry]
fn main() -> ! {
    let mut out = rt::start();
    let mut line = rt::Line::new();
    rt::calibrate(&mut out, &mut line);
    // SAFETY: the only references to CASE and PASS, taken once here; each initialised (to None) before the
    // reference is formed.
    let (case_slot, pass_slot) = unsafe {
        let c = core::ptr::addr_of_mut!(CASE).cast::<Option<SolveCase>>();
        c.write(None);
        let p = core::ptr::addr_of_mut!(PASS).cast::<Option<WindowPass>>();
        p.write(None);
        (&mut *c, &mut *p)
    };
    if let Err(e) = cost::snapshot_case(case_slot) {
        rt::fail(&mut out, &e);
    }
    let Some(case) = case_slot.as_ref() else {
        rt::fail(&mut out, &"case");
    };
    rt::mark(&mut out, "build-case");
    for kind in Snapshot::ALL {
        let (s, insn) = rt::instructions(|| cost::solve_snapshot(case, kind));
        let mut s = match s {
            Ok(s) => s,
            Err(e) => rt::fail(&mut out, &e),
        };
        emit(
            &mut out,
            &mut line,
            kind.name(),
            &Outcome::of_solution(&s, &case.truth),
            insn,
        );
        if kind == Snapshot::Weighted {
            let evaluations = s.evaluations;
            let (r, insn) = rt::instructions(|| cost::qualify_again(case, kind, &mut s));
            if let Err(e) = r {
                rt::fail(&mut out, &e);
            }
            // Report the evaluations of the verdict alone.
            let mut o = Outcome::of_solution(&s, &case.truth);
            o.evaluations = s.evaluations - evaluations;
            emit(&mut out, &mut line, "qualify", &o, insn);
        }
    }
    rt::mark(&mut out, "snapshot");
    if let Err(e) = WindowPass::build_into(pass_slot) {
        rt::fail(&mut out, &e);
    }
    let Some(pass) = pass_slot.as_ref() else {
        rt::fail(&mut out, &"window");
    };
    rt::mark(&mut out, "build-window");
    let models = pass.models();
    let epochs = pass.epochs(&models);
    let (s, insn) = rt::instructions(|| cost::solve_window_snapshot(&epochs));
    let s = match s {
        Ok(s) => s,
        Err(e) => rt::fail(&mut out, &e),
    };
    emit(
        &mut out,
        &mut line,
        "window-snapshot",
        &Outcome::of_solution(&s, &pass.truth),
        insn,
    );
    for k in WINDOW_LENGTHS {
        let (w, insn) = rt::instructions(|| cost::fit_window(&epochs, k));
        let w = match w {
            Ok(w) => w,
            Err(e) => rt::fail(&mut out, &e),
        };
        let mut name: heapless::String<16> = heapless::String::new();
        if write!(name, "window-{k}").is_err() {
            rt::fail(&mut out, &"name");
        }
        emit(&mut out, &mut line, &name, &Outcome::of_window(&w, &pass.truth), insn);
    }
    rt::mark(&mut out, "window");
    let _ = write!(line, "stack used_bytes={}", rt::peak());
    line.emit(&mut out);
    rt::pass(&mut out)
}
