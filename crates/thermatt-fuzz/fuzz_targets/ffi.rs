//! Every C-ABI entry point of thermatt-ffi, driven through the rlib's `extern "C"` functions in an arbitrary
//! order: the input is a sequence of op codes, each with arbitrary arguments (structs built field by field from
//! fuzzer bytes, strings as raw bytes, NULL pointers, short and misaligned storage).
//!
//! Invariants: no panic (a panic across `extern "C"` aborts, which libFuzzer reports); every status is one of
//! the documented codes; outputs are written only on success (a sentinel result survives every failing get);
//! every field of a status-OK result is finite and within its documented range, and its iteration and descent
//! counts are within the configured bounds.
//!
//! Harness bounds (time per input, not contract limits): at most 64 ops; solve restarts ≤ 8 (NULL options, i.e.
//! 1000 restarts, at most once per input); pipeline restarts ≤ 8 cold / 4 warm; ≤ 255 samples per ramp op.
#![no_main]

use arbitrary::Arbitrary;
use core::ffi::c_void;
use libfuzzer_sys::fuzz_target;
use std::ffi::{CStr, CString};
use thermatt_ffi::*;
use thermatt_fuzz::{finite, Num};

const TLE1: &str = "1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753";
const TLE2: &str = "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667";
const UTC: &str = "2000-06-27T18:50:19Z";

/// The descent iteration bound of the default solver settings (`DescentConfig::default().max_iterations`).
const MAX_ITERATIONS: u32 = 100;
/// The documented status codes are 0..=19.
const STATUS_COUNT: u32 = 20;
/// Exclusion codes are 0..=12.
const EXCLUSION_COUNT: u8 = 13;

#[derive(Debug, Arbitrary)]
enum Text {
    /// The valid base string with byte edits (position, byte).
    Edited(Vec<(u8, u8)>),
    /// Raw bytes (NULs dropped).
    Raw(Vec<u8>),
    Null,
}

impl Text {
    fn build(&self, base: &str) -> Option<CString> {
        match self {
            Text::Edited(edits) => {
                let mut b = base.as_bytes().to_vec();
                for &(pos, byte) in edits.iter().take(8) {
                    let i = usize::from(pos) % (b.len() + 1);
                    if byte == 0 {
                        b.truncate(i);
                    } else if let Some(slot) = b.get_mut(i) {
                        *slot = byte;
                    } else {
                        b.push(byte);
                    }
                }
                CString::new(b).ok()
            }
            Text::Raw(raw) => CString::new(raw.iter().copied().filter(|&c| c != 0).take(200).collect::<Vec<_>>()).ok(),
            Text::Null => None,
        }
    }
}

#[derive(Debug, Arbitrary)]
enum Op {
    StatusStr(u32),
    ContextSize,
    Init {
        short_by: u16,
        misalign: u8,
        null_out: bool,
    },
    Kepler {
        v: [Num; 5],
        null: bool,
    },
    Tle {
        l1: Text,
        l2: Text,
    },
    ArgLatitude(Num),
    TimeSinceNode(Num),
    SunEquinox(Num),
    Utc(Text),
    Preset(u32),
    Sensors {
        s: Vec<([Num; 3], Num, Num)>,
        count: u8,
        null: bool,
    },
    PushFluxes {
        v: Vec<Num>,
        count: u8,
        null: bool,
    },
    Solve {
        restarts: u8,
        seed: u64,
        albedo: u32,
        null_options: bool,
    },
    GetResult {
        null_out: bool,
    },
    PipelineInit {
        channels: Vec<(u32, [Num; 3])>,
        count: u8,
        dt: Num,
        sigma: Num,
        future_steps: u8,
        warm: u8,
        cold: u8,
        seed: u64,
        short_by: u16,
        misalign: u8,
        default_config: bool,
    },
    PushTemperatures {
        t: Num,
        temps: Vec<Num>,
        count: u8,
        null: bool,
    },
    /// `n` samples at `t0 + k·dt` of a smooth temperature, one channel possibly faulty from sample `fault_from`.
    Ramp {
        n: u8,
        t0: Num,
        dt: Num,
        base_c: Num,
        slope: Num,
        fault_channel: u8,
        fault_from: u8,
        fault: Num,
    },
    Estimate(Num),
    PipelineGetResult {
        null_out: bool,
    },
    NullContextCalls,
}

#[repr(C, align(16))]
#[derive(Clone, Copy)]
struct Block([u8; 16]);

struct Storage {
    blocks: Vec<Block>,
}

impl Storage {
    fn new(bytes: usize) -> Self {
        Storage {
            blocks: vec![Block([0; 16]); bytes / 16 + 2],
        }
    }
    /// A pointer `misalign` bytes past a 16-byte boundary, valid for `len()` bytes from there.
    fn ptr(&mut self, misalign: usize) -> *mut c_void {
        // SAFETY: misalign < 16 and the buffer has one spare block.
        unsafe { self.blocks.as_mut_ptr().cast::<u8>().add(misalign % 16).cast() }
    }
    fn len(&self) -> usize {
        (self.blocks.len() - 1) * 16
    }
}

fn check_status(s: thermatt_status) -> bool {
    let code = s as u32;
    assert!(code < STATUS_COUNT, "undocumented status {code}");
    let text = unsafe { CStr::from_ptr(thermatt_status_str(code)) };
    assert!(!text.to_bytes().is_empty());
    s == thermatt_status::Ok
}

fn sentinel() -> thermatt_result {
    // SAFETY: every field of thermatt_result is a number, a bool or a C enum whose value 0 is valid.
    let mut r: thermatt_result = unsafe { core::mem::zeroed() };
    r.pitch_deg = -12345.0;
    r.sensor_count = 0xdead;
    r
}

/// Every field of an OK result is finite and in range; `max_descents` bounds `restarts`, and for a flux solve
/// `iterations` ≤ `restarts` × the descent bound.
fn check_result(r: &thermatt_result, max_descents: u32, flux_solve: bool) {
    for (v, what) in [
        (r.pitch_deg, "pitch"),
        (r.yaw_deg, "yaw"),
        (r.roll_deg, "roll"),
        (r.cost_w2_m4, "cost"),
        (r.t_s, "t_s"),
        (r.data_age_s, "data_age_s"),
    ] {
        finite(v, what);
    }
    assert!((-90.0..=90.0).contains(&r.pitch_deg), "pitch {}", r.pitch_deg);
    assert!(
        r.yaw_deg > -180.0 - 1e-9 && r.yaw_deg <= 180.0 + 1e-9,
        "yaw {}",
        r.yaw_deg
    );
    assert!(
        r.roll_deg > -180.0 - 1e-9 && r.roll_deg <= 180.0 + 1e-9,
        "roll {}",
        r.roll_deg
    );
    assert!(r.cost_w2_m4 >= 0.0);
    for q in r.quaternion_wxyz {
        finite(q, "quaternion");
    }
    let norm = r.quaternion_wxyz.iter().map(|q| q * q).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-3, "quaternion norm {norm}");
    for v in r.residuals_w_m2 {
        finite(v, "residual");
    }
    assert!(r.sensor_count as usize <= THERMATT_MAX_SENSORS);
    assert!(r.candidate_count as usize <= THERMATT_MAX_CANDIDATES);
    for c in r.candidates.iter().take(r.candidate_count as usize) {
        for v in [c.pitch_deg, c.yaw_deg, c.roll_deg, c.cost_w2_m4] {
            finite(v, "candidate");
        }
    }
    for e in r.exclusions {
        assert!(e < EXCLUSION_COUNT, "exclusion code {e}");
    }
    assert!(r.restarts <= max_descents, "{} descents > {max_descents}", r.restarts);
    if flux_solve {
        assert!(
            r.iterations <= r.restarts.saturating_mul(MAX_ITERATIONS),
            "{} iterations over {} descents",
            r.iterations,
            r.restarts
        );
    }
}

fuzz_target!(|ops: Vec<Op>| {
    let mut ctx_storage = Storage::new(THERMATT_CONTEXT_SIZE);
    let mut pl_storage = Storage::new(THERMATT_PIPELINE_SIZE);
    let mut pl: *mut thermatt_pipeline = core::ptr::null_mut();
    // Bounds of the last successful solve / pipeline init, for the result checks.
    let mut solve_restarts: u32 = 0;
    let mut pipeline_descents: u32 = 0;
    let mut null_options_used = false;
    let mut ctx: *mut thermatt_context = core::ptr::null_mut();
    // SAFETY: the storage is live, aligned and large enough; `ctx` is writable.
    assert!(check_status(unsafe {
        thermatt_context_init(ctx_storage.ptr(0), ctx_storage.len(), &mut ctx)
    }));
    for op in ops.iter().take(64) {
        // SAFETY: every pointer handed over is NULL, a live handle from an init call, or points at a live buffer
        // of at least the size passed; strings are NUL-terminated CStrings.
        unsafe {
            match op {
                Op::StatusStr(code) => {
                    assert!(!thermatt_status_str(*code).is_null());
                }
                Op::ContextSize => assert_eq!(thermatt_context_size(), THERMATT_CONTEXT_SIZE),
                Op::Init {
                    short_by,
                    misalign,
                    null_out,
                } => {
                    let m = usize::from(*misalign % 4) * 4; // 0, 4, 8, 12
                    let size = THERMATT_CONTEXT_SIZE.saturating_sub(usize::from(*short_by % 64));
                    let mut out = core::ptr::null_mut();
                    let outp = if *null_out {
                        core::ptr::null_mut()
                    } else {
                        &mut out as *mut _
                    };
                    let s = thermatt_context_init(ctx_storage.ptr(m), size, outp);
                    if check_status(s) {
                        assert!(m == 0 && size >= THERMATT_CONTEXT_SIZE && !*null_out);
                        ctx = out;
                    } else {
                        assert!(out.is_null(), "output written on failure");
                        // A failed re-init leaves the old handle as it was (the storage is not touched).
                    }
                }
                Op::Kepler { v, null } => {
                    let k = thermatt_kepler {
                        perigee_altitude_km: v[0].get(-7000.0, 40_000.0),
                        apogee_altitude_km: v[1].get(-7000.0, 40_000.0),
                        raan_deg: v[2].get(-720.0, 720.0),
                        inclination_deg: v[3].get(-10.0, 190.0),
                        arg_perigee_deg: v[4].get(-720.0, 720.0),
                    };
                    let p = if *null { core::ptr::null() } else { &k as *const _ };
                    check_status(thermatt_set_orbit_kepler(ctx, p));
                }
                Op::Tle { l1, l2 } => {
                    let (a, b) = (l1.build(TLE1), l2.build(TLE2));
                    let pa = a.as_ref().map_or(core::ptr::null(), |s| s.as_ptr());
                    let pb = b.as_ref().map_or(core::ptr::null(), |s| s.as_ptr());
                    check_status(thermatt_set_orbit_tle(ctx, pa, pb));
                }
                Op::ArgLatitude(u) => {
                    check_status(thermatt_set_arg_latitude(ctx, u.get(-1000.0, 1000.0)));
                }
                Op::TimeSinceNode(t) => {
                    check_status(thermatt_set_time_since_node(ctx, t.get(-1e6, 1e6)));
                }
                Op::SunEquinox(d) => {
                    check_status(thermatt_set_sun_equinox(ctx, d.get(-1000.0, 1000.0)));
                }
                Op::Utc(t) => {
                    let s = t.build(UTC);
                    check_status(thermatt_set_utc(
                        ctx,
                        s.as_ref().map_or(core::ptr::null(), |s| s.as_ptr()),
                    ));
                }
                Op::Preset(p) => {
                    check_status(thermatt_set_sensors_preset(ctx, *p % 4));
                }
                Op::Sensors { s, count, null } => {
                    // A 32-entry buffer, so that counts past THERMATT_MAX_SENSORS are still valid reads.
                    let mut buf = [thermatt_sensor {
                        normal_body: [1.0, 0.0, 0.0],
                        absorptivity: 0.9,
                        emissivity: 0.9,
                    }; 32];
                    for (slot, (n, a, e)) in buf.iter_mut().zip(s) {
                        *slot = thermatt_sensor {
                            normal_body: [n[0].get(-1.0, 1.0), n[1].get(-1.0, 1.0), n[2].get(-1.0, 1.0)],
                            absorptivity: a.get(-0.1, 1.1),
                            emissivity: e.get(-0.1, 1.1),
                        };
                    }
                    let p = if *null { core::ptr::null() } else { buf.as_ptr() };
                    check_status(thermatt_set_sensors(ctx, p, usize::from(*count % 33)));
                }
                Op::PushFluxes { v, count, null } => {
                    let mut buf = [0.0f64; 32];
                    for (slot, x) in buf.iter_mut().zip(v) {
                        *slot = x.get(-10.0, 2000.0);
                    }
                    let p = if *null { core::ptr::null() } else { buf.as_ptr() };
                    check_status(thermatt_push_fluxes(ctx, p, usize::from(*count % 33)));
                }
                Op::Solve {
                    restarts,
                    seed,
                    albedo,
                    null_options,
                } => {
                    let mut o = thermatt_solve_options_default();
                    assert_eq!(o.restarts, 1000);
                    o.restarts = u32::from(*restarts % 9);
                    o.seed = *seed;
                    o.albedo_model = *albedo % 3;
                    let use_null = *null_options && !null_options_used;
                    null_options_used |= use_null;
                    let p = if use_null { core::ptr::null() } else { &o as *const _ };
                    if check_status(thermatt_solve(ctx, p)) {
                        solve_restarts = if use_null { 1000 } else { o.restarts };
                    }
                }
                Op::GetResult { null_out } => {
                    let mut out = sentinel();
                    let p = if *null_out {
                        core::ptr::null_mut()
                    } else {
                        &mut out as *mut _
                    };
                    if check_status(thermatt_get_result(ctx, p)) {
                        check_result(&out, solve_restarts, true);
                        assert!(out.exclusions.iter().all(|&e| e == 0));
                    } else {
                        assert!(out == sentinel(), "result written on failure");
                    }
                }
                Op::PipelineInit {
                    channels,
                    count,
                    dt,
                    sigma,
                    future_steps,
                    warm,
                    cold,
                    seed,
                    short_by,
                    misalign,
                    default_config,
                } => {
                    let mut buf = [thermatt_channel {
                        plate: 0,
                        normal_body: [1.0, 0.0, 0.0],
                    }; 32];
                    for (slot, (plate, n)) in buf.iter_mut().zip(channels) {
                        *slot = thermatt_channel {
                            plate: *plate % 3,
                            normal_body: [n[0].get(-1.0, 1.0), n[1].get(-1.0, 1.0), n[2].get(-1.0, 1.0)],
                        };
                    }
                    let mut cfg = thermatt_pipeline_config_default(dt.get(0.05, 30.0), sigma.get(0.001, 1.0));
                    if !*default_config {
                        cfg.future_steps = u32::from(*future_steps % 70);
                        cfg.warm_restarts = u32::from(*warm % 5);
                        cfg.cold_restarts = u32::from(*cold % 9);
                        cfg.seed = *seed;
                    } else {
                        assert_eq!((cfg.future_steps, cfg.warm_restarts, cfg.cold_restarts), (10, 4, 200));
                        cfg.cold_restarts = 8;
                    }
                    let m = usize::from(*misalign % 4) * 4;
                    let size = THERMATT_PIPELINE_SIZE.saturating_sub(usize::from(*short_by % 64));
                    let mut out = core::ptr::null_mut();
                    let s = thermatt_pipeline_init(
                        pl_storage.ptr(m),
                        size,
                        ctx,
                        buf.as_ptr(),
                        usize::from(*count % 33),
                        &cfg,
                        &mut out,
                    );
                    if check_status(s) {
                        pl = out;
                        let n = u32::from(*count % 33);
                        // Descents: the first solve's (cold restarts ≥ 1, or warm start + warm restarts), plus
                        // the outlier test's re-solve per channel from two starts and the warm restarts.
                        pipeline_descents =
                            cfg.cold_restarts.max(1).max(cfg.warm_restarts + 1) + n * (2 + cfg.warm_restarts);
                    } else {
                        assert!(out.is_null(), "output written on failure");
                    }
                }
                Op::PushTemperatures { t, temps, count, null } => {
                    let mut buf = [0.0f64; 32];
                    for (slot, x) in buf.iter_mut().zip(temps) {
                        *slot = x.get(-200.0, 200.0);
                    }
                    let p = if *null { core::ptr::null() } else { buf.as_ptr() };
                    check_status(thermatt_push_temperatures(
                        pl,
                        t.get(-10.0, 1e4),
                        p,
                        usize::from(*count % 33),
                    ));
                }
                Op::Ramp {
                    n,
                    t0,
                    dt,
                    base_c,
                    slope,
                    fault_channel,
                    fault_from,
                    fault,
                } => {
                    let dt = dt.get(0.1, 5.0);
                    let (base, slope) = (base_c.get(-50.0, 80.0), slope.get(-0.5, 0.5));
                    let t0 = t0.get(-100.0, 1e4);
                    for k in 0..usize::from(*n) {
                        let t = t0 + k as f64 * dt;
                        let mut temps = [0.0f64; THERMATT_MAX_SENSORS];
                        for (m, slot) in temps.iter_mut().enumerate() {
                            *slot = base + slope * t + 3.0 * (0.01 * t + m as f64).sin();
                            if m == usize::from(*fault_channel) && k >= usize::from(*fault_from) {
                                *slot = fault.get(-300.0, 1500.0);
                            }
                        }
                        // The channel count is unknown here; the wrong counts just return WRONG_SENSOR_COUNT.
                        for c in 3..=THERMATT_MAX_SENSORS {
                            if check_status(thermatt_push_temperatures(pl, t, temps.as_ptr(), c)) {
                                break;
                            }
                        }
                    }
                }
                Op::Estimate(t) => {
                    check_status(thermatt_estimate(pl, t.get(-10.0, 1e4)));
                }
                Op::PipelineGetResult { null_out } => {
                    let mut out = sentinel();
                    let p = if *null_out {
                        core::ptr::null_mut()
                    } else {
                        &mut out as *mut _
                    };
                    if check_status(thermatt_pipeline_get_result(pl, p)) {
                        check_result(&out, pipeline_descents, false);
                    } else {
                        assert!(out == sentinel(), "result written on failure");
                    }
                }
                Op::NullContextCalls => {
                    let n = core::ptr::null_mut();
                    assert_eq!(thermatt_set_arg_latitude(n, 0.0), thermatt_status::NullPointer);
                    assert_eq!(thermatt_solve(n, core::ptr::null()), thermatt_status::NullPointer);
                    assert_eq!(
                        thermatt_estimate(core::ptr::null_mut(), 0.0),
                        thermatt_status::NullPointer
                    );
                    let mut out = core::ptr::null_mut();
                    assert_eq!(
                        thermatt_context_init(core::ptr::null_mut(), THERMATT_CONTEXT_SIZE, &mut out),
                        thermatt_status::NullPointer
                    );
                }
            }
        }
    }
});
