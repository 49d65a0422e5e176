//! The emulated MAX31856 speaks the register protocol the real driver expects: one-shot conversions complete after
//! the conversion time of the simulated clock, results follow the trace, and an open circuit is reported.
#![cfg(all(not(target_os = "none"), feature = "emulator"))]

use thermatt_firmware::drivers::max31856::{Config, Max31856};
use thermatt_firmware::emulator::{EmulatedMax31856, SimClock, SimDelay, Trace};
use thermatt_firmware::{Faults, Measurement, ThermocoupleFrontEnd};

#[test]
fn one_shot_through_the_emulator() {
    let clock = SimClock::new();
    let trace = Trace::DRTP1_ORBIT;
    let mut dev = Max31856::new(EmulatedMax31856::new(&clock, trace, 0, 21.5));
    dev.configure(Config::default()).unwrap();
    // A read without waiting: 1SHOT still set.
    dev.trigger().unwrap();
    assert!(!dev.conversion_done().unwrap());
    // The driver's read waits the conversion time on the simulated clock, then decodes.
    let r = dev.read(&mut SimDelay(&clock)).unwrap();
    assert_eq!(clock.get_us(), Config::default().conversion_time_us() as u64);
    // First trace sample: 7.12 °C, quantised to 2⁻⁷ °C by the chip format.
    let Measurement::Linearised { hot_junction_c } = r.measurement else {
        panic!("{r:?}")
    };
    assert!((hot_junction_c - 7.12).abs() <= 1.0 / 256.0, "{hot_junction_c}");
    assert_eq!(r.cold_junction_c, 21.5);
    assert_eq!(r.faults, Faults::NONE);
}

#[test]
fn continuous_mode_follows_the_trace_and_reports_an_open_circuit() {
    let clock = SimClock::new();
    let trace = Trace::DRTP1_ORBIT;
    let mut dev = Max31856::new(EmulatedMax31856::new(&clock, trace, 10, 21.5));
    dev.configure(Config::default()).unwrap();
    let mut dev = dev.into_continuous().map_err(|e| e.error).unwrap();
    let mut delay = SimDelay(&clock);
    for k in 0..20u64 {
        clock.advance_us(if k == 0 { 0 } else { trace.dt_us });
        let r = dev.read(&mut delay).unwrap();
        let want = trace.celsius_at(clock.get_us(), 10).unwrap();
        let Measurement::Linearised { hot_junction_c } = r.measurement else {
            panic!()
        };
        assert!(
            (hot_junction_c - want).abs() <= 1.0 / 256.0,
            "{k}: {hot_junction_c} vs {want}"
        );
    }
    let mut emu = dev.into_one_shot().map_err(|e| e.error).unwrap().release();
    emu.set_open_circuit(true);
    let mut dev = Max31856::new(emu).into_continuous().map_err(|e| e.error).unwrap();
    let r = dev.read(&mut delay).unwrap();
    assert!(r.faults.contains(Faults::OPEN) && r.faults.invalidates_reading());
}

/// The compiled-in case-2 window (keyframes + i8 steps) decodes to exactly the values of
/// `firmware/data/case2_window.csv`, sample by sample, and ends where the file ends.
#[test]
fn case2_window_decodes_to_the_csv() {
    let csv = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../data/case2_window.csv")).unwrap();
    let rows: Vec<Vec<i64>> = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 1000, "{} rows", rows.len());
    for plate in 0..6 {
        let trace = Trace::case2_window(plate).unwrap();
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(
                trace.samples.get(i).map(i64::from),
                Some(row[plate + 1]),
                "plate {plate} sample {i}"
            );
        }
        assert_eq!(trace.samples.get(rows.len()), None, "plate {plate} runs past the file");
    }
    assert!(Trace::case2_window(6).is_none());
}
