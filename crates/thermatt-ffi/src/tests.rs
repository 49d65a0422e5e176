//! Rust-side tests of the C contract (the C tests in `tests/c/` exercise the same through the real ABI).

use super::*;
use core::ptr;

#[repr(C, align(16))]
struct Storage([u8; THERMATT_CONTEXT_SIZE]);

fn new_ctx(storage: &mut Storage) -> *mut thermatt_context {
    let mut ctx = ptr::null_mut();
    // SAFETY: the storage is large and aligned enough; `ctx` is writable.
    let s = unsafe { thermatt_context_init(storage.0.as_mut_ptr().cast(), THERMATT_CONTEXT_SIZE, &mut ctx) };
    assert_eq!(s, thermatt_status::Ok);
    ctx
}

#[test]
fn context_fits_its_storage() {
    assert!(core::mem::size_of::<Context>() <= THERMATT_CONTEXT_SIZE);
    println!("size_of::<Context>() = {}", core::mem::size_of::<Context>());
}

#[test]
fn case_2_1_from_fluxes() {
    let mut storage = Storage([0; THERMATT_CONTEXT_SIZE]);
    let ctx = new_ctx(&mut storage);
    let k = thermatt_kepler {
        perigee_altitude_km: 400.0,
        apogee_altitude_km: 600.0,
        raan_deg: 40.0,
        inclination_deg: 50.0,
        arg_perigee_deg: 60.0,
    };
    let fluxes = [4.4070, 25.8733, 111.3521, 578.8731, 1148.7628, 773.4674];
    // SAFETY: `ctx` is initialised, pointers are valid.
    unsafe {
        assert_eq!(thermatt_set_orbit_kepler(ctx, &k), thermatt_status::Ok);
        assert_eq!(thermatt_set_arg_latitude(ctx, 81.0), thermatt_status::Ok);
        assert_eq!(thermatt_set_sun_equinox(ctx, 0.0), thermatt_status::Ok);
        assert_eq!(thermatt_set_sensors_preset(ctx, 0), thermatt_status::Ok);
        let mut r = core::mem::zeroed::<thermatt_result>();
        assert_eq!(thermatt_get_result(ctx, &mut r), thermatt_status::NoResult);
        assert_eq!(thermatt_solve(ctx, ptr::null()), thermatt_status::WrongOrder);
        assert_eq!(thermatt_push_fluxes(ctx, fluxes.as_ptr(), 6), thermatt_status::Ok);
        let opts = thermatt_solve_options {
            restarts: 100,
            seed: 3,
            albedo_model: 0,
        };
        assert_eq!(thermatt_solve(ctx, &opts), thermatt_status::Ok);
        assert_eq!(thermatt_get_result(ctx, &mut r), thermatt_status::Ok);
        // Fluxes rounded to 1e-4 W/m²: the solution moves by ≲ 1e-4 / |∂q/∂ξ| ≈ 1e-7 rad.
        assert!(
            (r.pitch_deg - 50.0).abs() < 1e-3 && (r.yaw_deg - 50.0).abs() < 1e-3 && (r.roll_deg - 50.0).abs() < 1e-3
        );
        assert!(r.yaw_observable && !r.in_shadow);
        assert_eq!(r.sensor_count, 6);
        assert_eq!(r.sensor_mask, 0b11_1111);
    }
}

#[test]
fn status_strings_are_distinct_and_never_null() {
    let mut seen = std::collections::BTreeSet::new();
    for code in 0..20u32 {
        let p = thermatt_status_str(code);
        assert!(!p.is_null());
        // SAFETY: static NUL-terminated strings.
        let s = unsafe { CStr::from_ptr(p) }.to_str().unwrap().to_string();
        assert!(seen.insert(s));
    }
    // SAFETY: as above.
    let unknown = unsafe { CStr::from_ptr(thermatt_status_str(999)) };
    assert_eq!(unknown.to_str().unwrap(), "unknown status code");
}

#[test]
fn bad_inputs_get_their_codes_and_write_nothing() {
    let mut storage = Storage([0; THERMATT_CONTEXT_SIZE]);
    // SAFETY: the calls below pass NULL or valid pointers by construction.
    unsafe {
        let mut out = ptr::null_mut();
        assert_eq!(
            thermatt_context_init(ptr::null_mut(), 4096, &mut out),
            thermatt_status::NullPointer
        );
        assert_eq!(
            thermatt_context_init(storage.0.as_mut_ptr().cast(), 16, &mut out),
            thermatt_status::StorageTooSmall
        );
        assert_eq!(
            thermatt_context_init(
                storage.0.as_mut_ptr().add(1).cast(),
                THERMATT_CONTEXT_SIZE - 1,
                &mut out
            ),
            thermatt_status::StorageTooSmall
        );
        assert!(out.is_null(), "nothing written on failure");
        let ctx = new_ctx(&mut storage);
        let bad = thermatt_kepler {
            perigee_altitude_km: 600.0,
            apogee_altitude_km: 400.0,
            raan_deg: 0.0,
            inclination_deg: 10.0,
            arg_perigee_deg: 0.0,
        };
        assert_eq!(thermatt_set_orbit_kepler(ctx, &bad), thermatt_status::BadOrbit);
        let nan = thermatt_kepler {
            raan_deg: f64::NAN,
            ..bad
        };
        assert_eq!(thermatt_set_orbit_kepler(ctx, &nan), thermatt_status::NonFinite);
        assert_eq!(
            thermatt_set_orbit_kepler(ctx, ptr::null()),
            thermatt_status::NullPointer
        );
        assert_eq!(
            thermatt_set_orbit_kepler(ptr::null_mut(), &bad),
            thermatt_status::NullPointer
        );
        assert_eq!(thermatt_set_sensors_preset(ctx, 7), thermatt_status::UnknownValue);
        assert_eq!(
            thermatt_push_fluxes(ctx, [1.0].as_ptr(), 1),
            thermatt_status::WrongOrder
        );
        assert_eq!(thermatt_set_sensors_preset(ctx, 0), thermatt_status::Ok);
        assert_eq!(
            thermatt_push_fluxes(ctx, [1.0; 5].as_ptr(), 5),
            thermatt_status::WrongSensorCount
        );
        assert_eq!(
            thermatt_push_fluxes(ctx, [1.0, 2.0, f64::NAN, 1.0, 1.0, 1.0].as_ptr(), 6),
            thermatt_status::NonFinite
        );
        assert_eq!(
            thermatt_push_fluxes(ctx, [1.0, 2.0, -3.0, 1.0, 1.0, 1.0].as_ptr(), 6),
            thermatt_status::NegativeFlux
        );
        let flat = [
            thermatt_sensor {
                normal_body: [1.0, 0.0, 0.0],
                absorptivity: 0.9,
                emissivity: 0.9,
            },
            thermatt_sensor {
                normal_body: [0.0, 1.0, 0.0],
                absorptivity: 0.9,
                emissivity: 0.9,
            },
            thermatt_sensor {
                normal_body: [-1.0, 0.0, 0.0],
                absorptivity: 0.9,
                emissivity: 0.9,
            },
        ];
        let zero = [thermatt_sensor {
            normal_body: [0.0; 3],
            absorptivity: 0.9,
            emissivity: 0.9,
        }];
        assert_eq!(thermatt_set_sensors(ctx, zero.as_ptr(), 1), thermatt_status::OutOfRange);
        let hot = [thermatt_sensor {
            normal_body: [1.0, 0.0, 0.0],
            absorptivity: 1.5,
            emissivity: 0.9,
        }];
        assert_eq!(thermatt_set_sensors(ctx, hot.as_ptr(), 1), thermatt_status::OutOfRange);
        assert_eq!(
            thermatt_set_sensors(ctx, flat.as_ptr(), 0),
            thermatt_status::WrongSensorCount
        );
        assert_eq!(thermatt_set_sensors(ctx, flat.as_ptr(), 3), thermatt_status::Ok);
        assert_eq!(
            thermatt_push_fluxes(ctx, [100.0, 200.0, 300.0].as_ptr(), 3),
            thermatt_status::Ok
        );
        assert_eq!(
            thermatt_solve(ctx, ptr::null()),
            thermatt_status::WrongOrder,
            "no orbit yet"
        );
        let k = thermatt_kepler {
            perigee_altitude_km: 500.0,
            apogee_altitude_km: 500.0,
            ..bad
        };
        assert_eq!(thermatt_set_orbit_kepler(ctx, &k), thermatt_status::Ok);
        assert_eq!(thermatt_set_arg_latitude(ctx, 0.0), thermatt_status::Ok);
        assert_eq!(thermatt_set_sun_equinox(ctx, 0.0), thermatt_status::Ok);
        assert_eq!(thermatt_solve(ctx, ptr::null()), thermatt_status::SensorsDoNotSpan);
        let opts = thermatt_solve_options {
            restarts: 10,
            seed: 1,
            albedo_model: 9,
        };
        assert_eq!(thermatt_solve(ctx, &opts), thermatt_status::UnknownValue);
        assert_eq!(thermatt_set_utc(ctx, c"not a date".as_ptr()), thermatt_status::BadTime);
        assert_eq!(
            thermatt_set_orbit_tle(ctx, c"1 bad".as_ptr(), c"2 bad".as_ptr()),
            thermatt_status::BadTle
        );
        let mut r = core::mem::zeroed::<thermatt_result>();
        r.pitch_deg = 123.0;
        assert_eq!(thermatt_get_result(ctx, &mut r), thermatt_status::NoResult);
        assert_eq!(r.pitch_deg, 123.0, "nothing written on failure");
        // Uninitialised storage is rejected by the magic number.
        let mut raw = Storage([0; THERMATT_CONTEXT_SIZE]);
        assert_eq!(
            thermatt_set_sun_equinox(raw.0.as_mut_ptr().cast(), 0.0),
            thermatt_status::NotInitialised
        );
    }
}

/// Found by the `ffi` fuzz target (`docs/RELIABILITY.md`): a TLE checksum character below `'0'` panicked inside
/// `sgp4` (u8 overflow) in builds with overflow checks, which aborts a C caller. It is a `BAD_TLE` status now.
#[test]
fn fuzz_ffi_tle_checksum_below_zero_digit_is_bad_tle() {
    let mut storage = Storage([0; THERMATT_CONTEXT_SIZE]);
    let ctx = new_ctx(&mut storage);
    let l1 = c"1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753";
    let l2 = c"2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667";
    let bad1 = c"1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  475!";
    let bad2 = c"2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.8241915741366/";
    // SAFETY: `ctx` is live; the strings are NUL-terminated.
    unsafe {
        assert_eq!(
            thermatt_set_orbit_tle(ctx, l1.as_ptr(), l2.as_ptr()),
            thermatt_status::Ok
        );
        assert_eq!(
            thermatt_set_orbit_tle(ctx, bad1.as_ptr(), l2.as_ptr()),
            thermatt_status::BadTle
        );
        assert_eq!(
            thermatt_set_orbit_tle(ctx, l1.as_ptr(), bad2.as_ptr()),
            thermatt_status::BadTle
        );
    }
}
