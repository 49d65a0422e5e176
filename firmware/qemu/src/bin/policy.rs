//! The solver policies on QEMU's mps2-an386 (Cortex-M4F), f32: instructions of a cold determination (Faithful,
//! 1000 random restarts, against Smart, the closed-form initializer + k random restarts, k = 0 and 8) and of a
//! warm one (one descent from the truth moved by (2°, −2°, 2°), against Smart k = 0 with that start added), on the
//! three dissertation cases of `thermatt-qemu`; one `policy …` line per solve, then a semihosting exit status.
//!
//! A measurement only (issue 10's ratio on the target), not the firmware: Smart links the initializer (≈ 7 KB),
//! so this binary is not held to the flash budget. Measurements: see `rt.rs`.
#![no_std]
#![no_main]

#[path = "../rt.rs"]
mod rt;

use core::fmt::Write as _;
use core::mem::MaybeUninit;

use cortex_m_rt::entry;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::attitude::{solve, PlateModel, Policy, Problem, RestartConfig, Solution};
use thermatt::frames::Attitude;
use thermatt_firmware::demo::{self, SolveCase, CASES};

/// One measured determination: mode, policy name, policy, Faithful restarts, warm start.
type Run = (&'static str, &'static str, Policy, usize, Option<Attitude<f32>>);

/// The case (≈ 500 B) in static storage; `main` writes `None` before use.
static mut CASE: MaybeUninit<Option<SolveCase>> = MaybeUninit::uninit();

#[entry]
fn main() -> ! {
    let mut out = rt::start();
    let mut line = rt::Line::new();
    rt::calibrate(&mut out, &mut line);
    // SAFETY: the only reference to CASE, taken once here; initialised (to None) before the reference is formed.
    let slot = unsafe {
        let p = core::ptr::addr_of_mut!(CASE).cast::<Option<SolveCase>>();
        p.write(None);
        &mut *p
    };
    for spec in CASES {
        if let Err(e) = SolveCase::build_into(spec, slot) {
            rt::fail(&mut out, &e);
        }
        let Some(case) = slot.as_ref() else {
            rt::fail(&mut out, &"case");
        };
        let warm = match case.warm_start() {
            Ok(s) => s,
            Err(e) => rt::fail(&mut out, &e),
        };
        let runs: [Run; 5] = [
            ("cold", "faithful", Policy::Faithful, demo::COLD_RESTARTS, None),
            (
                "cold",
                "smart-k0",
                Policy::Smart { restarts: 0 },
                demo::COLD_RESTARTS,
                None,
            ),
            (
                "cold",
                "smart-k8",
                Policy::Smart { restarts: 8 },
                demo::COLD_RESTARTS,
                None,
            ),
            ("warm", "faithful", Policy::Faithful, 0, Some(warm)),
            ("warm", "smart-k0", Policy::Smart { restarts: 0 }, 0, Some(warm)),
        ];
        for (mode, name, policy, restarts, start) in runs {
            let (s, insn) = rt::instructions(|| solve_with(case, policy, restarts, start));
            let s = match s {
                Ok(s) => s,
                Err(e) => rt::fail(&mut out, &e),
            };
            let err_deg = s.attitude.rotation_angle_to(&case.truth).to_degrees();
            let _ = write!(
                line,
                "policy case={} mode={mode} policy={name} err_deg={err_deg} restarts={} evals={} instructions={insn}",
                case.spec.name, s.restarts, s.evaluations
            );
            line.emit(&mut out);
        }
    }
    rt::mark(&mut out, "policy");
    let _ = write!(line, "stack used_bytes={}", rt::peak());
    line.emit(&mut out);
    rt::pass(&mut out)
}

/// One determination of `case` by `policy` (`restarts`: the Faithful count, and Smart's fall-back), seed
/// [`demo::SEED`], with `start` as an extra start.
#[inline(never)]
fn solve_with(
    case: &SolveCase,
    policy: Policy,
    restarts: usize,
    start: Option<Attitude<f32>>,
) -> Result<Solution<f32>, demo::DemoError> {
    let model = PlateModel::new(&case.ctx, &case.plates);
    let problem = Problem::new(&model, &case.measured_w_m2)?;
    let config = RestartConfig::<f32> {
        restarts,
        policy,
        ..RestartConfig::default()
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(demo::SEED);
    let starts = start.as_slice();
    Ok(solve(&problem, &config, starts, &mut rng)?)
}
