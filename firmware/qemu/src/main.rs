//! thermatt on QEMU's mps2-an386 (Cortex-M4F): the real MAX31856 driver against emulated chips replaying a
//! fixture trace, the acquisition layer, six online IHCP estimators, and the attitude solver on dissertation
//! cases, all in f32; results over semihosting, then a semihosting exit status (0 = pass).
//!
//! Measurements printed for `firmware/check-budget.py` (instruction counts and the painted stack): see `rt.rs`.
#![no_std]
#![no_main]

mod rt;

use core::fmt::Write as _;
use core::mem::MaybeUninit;

use cortex_m_rt::entry;
use cortex_m_semihosting::hio;
use thermatt::ihcp::PlateEstimator;
use thermatt::thermocouple::ThermocoupleType;
use thermatt_firmware::demo::{self, SolveCase, CASES};

/// Big state lives in static storage (const-initialised, so no temporary on the stack): the six IHCP
/// estimators and the solver case with its ≈ 6 KB epoch context.
/// Uninitialised (in .bss, so no initial image in flash); `main` writes `None` into each before use.
static mut ESTIMATORS: MaybeUninit<[Option<PlateEstimator<f32>>; demo::CHANNELS]> = MaybeUninit::uninit();
static mut CASE: MaybeUninit<Option<SolveCase>> = MaybeUninit::uninit();

#[entry]
fn main() -> ! {
    let mut out = rt::start();
    let mut line = rt::Line::new();

    rt::calibrate(&mut out, &mut line);

    rt::mark(&mut out, "start");
    phase_tc(&mut out, &mut line);
    rt::mark(&mut out, "tc");

    // SAFETY: the only reference to ESTIMATORS, taken once here (no interrupt handler touches it); every
    // element is initialised (to None) before the reference is formed.
    let estimators = unsafe {
        let p = core::ptr::addr_of_mut!(ESTIMATORS).cast::<Option<PlateEstimator<f32>>>();
        for i in 0..demo::CHANNELS {
            p.add(i).write(None);
        }
        &mut *core::ptr::addr_of_mut!(ESTIMATORS).cast::<[Option<PlateEstimator<f32>>; demo::CHANNELS]>()
    };
    phase_ihcp(&mut out, &mut line, estimators);
    rt::mark(&mut out, "ihcp");

    // SAFETY: as for ESTIMATORS.
    let slot = unsafe {
        let p = core::ptr::addr_of_mut!(CASE).cast::<Option<SolveCase>>();
        p.write(None);
        &mut *p
    };
    for spec in CASES {
        build_case(&mut out, spec, slot);
        rt::mark(&mut out, "case_build");
        let Some(case) = slot.as_ref() else {
            rt::fail(&mut out, &"case");
        };
        phase_solve(&mut out, &mut line, case);
        rt::mark(&mut out, "solve");
    }

    let (_, size) = rt::stack_high_water();
    let used = rt::peak();
    let _ = write!(
        line,
        "stack used_bytes={used} region_bytes={size} estimators_bytes={} case_bytes={}",
        core::mem::size_of::<[Option<PlateEstimator<f32>>; demo::CHANNELS]>(),
        core::mem::size_of::<SolveCase>()
    );
    line.emit(&mut out);
    rt::pass(&mut out)
}

/// Thermocouple conversion on target (f64 in software: the FPU is single precision).
#[inline(never)]
fn phase_tc(out: &mut hio::HostStream, line: &mut rt::Line) {
    let (t, insn) = rt::instructions(|| ThermocoupleType::K.compensated_temperature_c_f32(3.1016, 25.0));
    match t {
        Ok(t) => {
            let _ = write!(line, "tc type=K emf_mv=3.1016 cj_c=25 t_c={t} instructions={insn}");
            line.emit(out);
        }
        Err(e) => rt::fail(out, &e),
    }
}

/// The estimate callback, as a trait object.
type Report<'a> = &'a mut dyn FnMut(&demo::IhcpEvent);

/// IHCP on six emulated MAX31856 channels through the real driver and the acquisition layer.
#[inline(never)]
fn phase_ihcp(
    out: &mut hio::HostStream,
    line: &mut rt::Line,
    estimators: &mut [Option<PlateEstimator<f32>>; demo::CHANNELS],
) {
    let r = match demo::ihcp_estimators_into(estimators) {
        Ok(r) => r,
        Err(e) => rt::fail(out, &e),
    };
    rt::mark(out, "ihcp_init");
    // First a silent run, to count the pipeline's own instructions (emulated SPI chips, driver, acquisition,
    // IHCP) without the output formatting; then a fresh run that prints every estimate.
    // Both runs pass `&mut dyn FnMut` so that `run_ihcp` is instantiated once (flash).
    let mut quiet = |_: &demo::IhcpEvent| {};
    let (silent, silent_insn) = rt::instructions(|| demo::run_ihcp(estimators, r, &mut quiet as Report<'_>));
    if let Err(e) = silent {
        rt::fail(out, &e);
    }
    let _ = write!(
        line,
        "ihcp_silent rounds={} channels={} instructions={silent_insn} per_channel_sample={}",
        demo::ROUNDS,
        demo::CHANNELS,
        silent_insn / (demo::ROUNDS * demo::CHANNELS) as u64
    );
    line.emit(out);
    let r = match demo::ihcp_estimators_into(estimators) {
        Ok(r) => r,
        Err(e) => rt::fail(out, &e),
    };
    let (summary, insn) = rt::instructions(|| {
        let mut print = |e: &demo::IhcpEvent| {
            let mut l = rt::Line::new();
            let _ = demo::write_ihcp_line(&mut l, e);
            l.emit(out);
        };
        demo::run_ihcp(estimators, r, &mut print as Report<'_>)
    });
    let summary = match summary {
        Ok(s) => s,
        Err(e) => rt::fail(out, &e),
    };
    let _ = write!(
        line,
        "ihcp_summary rounds={} missed={} samples={} errors={} rejected={} estimates={} r={} instructions={}",
        summary.rounds,
        summary.missed,
        summary.samples,
        summary.channel_errors,
        summary.rejected,
        summary.estimates,
        summary.future_steps,
        insn
    );
    line.emit(out);
}

/// Builds a dissertation case in static storage.
#[inline(never)]
fn build_case(out: &mut hio::HostStream, spec: demo::CaseSpec, slot: &mut Option<SolveCase>) {
    if let Err(e) = SolveCase::build_into(spec, slot) {
        rt::fail(out, &e);
    }
}

/// Cold (1000 restarts) and warm (one start) solves of a case.
#[inline(never)]
fn phase_solve(out: &mut hio::HostStream, line: &mut rt::Line, case: &SolveCase) {
    let (cold, cold_insn) = rt::instructions(|| case.solve_cold(demo::COLD_RESTARTS, demo::SEED));
    let cold = match cold {
        Ok(s) => s,
        Err(e) => rt::fail(out, &e),
    };
    let start = match case.warm_start() {
        Ok(s) => s,
        Err(e) => rt::fail(out, &e),
    };
    let (warm, warm_insn) = rt::instructions(|| case.solve_warm(&start));
    let warm = match warm {
        Ok(s) => s,
        Err(e) => rt::fail(out, &e),
    };
    for (mode, s, insn) in [("cold", &cold, cold_insn), ("warm", &warm, warm_insn)] {
        let _ = demo::write_solve_line(line, case, mode, s);
        let _ = write!(line, " instructions={insn}");
        line.emit(out);
    }
}
