//! The acquisition layer: schedule, per-channel time stamps, unit conversion, fault and error handling.
#![cfg(not(target_os = "none"))]

use core::cell::Cell;
use embedded_hal::delay::DelayNs;
use thermatt::thermocouple::ThermocoupleType;
use thermatt_firmware::{
    Acquisition, ChannelError, ChannelSample, Faults, Measurement, MonotonicClock, Reading, TemperatureSink,
    ThermocoupleFrontEnd,
};

/// A clock the test moves; each front-end read takes `read_us`.
struct Clock<'a>(&'a Cell<u64>);

impl MonotonicClock for Clock<'_> {
    fn now_us(&mut self) -> u64 {
        self.0.get()
    }
}

struct Delay;
impl DelayNs for Delay {
    fn delay_ns(&mut self, _ns: u32) {}
}

/// A scripted channel: returns `reading` (or an error) and advances the shared clock by 1 ms per read.
struct Fake<'a> {
    now: &'a Cell<u64>,
    reading: Result<Reading, &'static str>,
}

impl ThermocoupleFrontEnd for Fake<'_> {
    type Error = &'static str;
    fn read<D: DelayNs>(&mut self, _delay: &mut D) -> Result<Reading, Self::Error> {
        self.now.set(self.now.get() + 1_000);
        self.reading
    }
}

#[derive(Default)]
struct Collect(Vec<ChannelSample>);
impl TemperatureSink for Collect {
    fn accept(&mut self, s: &ChannelSample) {
        self.0.push(*s);
    }
}

fn linearised(c: f32) -> Result<Reading, &'static str> {
    Ok(Reading {
        measurement: Measurement::Linearised { hot_junction_c: c },
        cold_junction_c: 20.0,
        faults: Faults::NONE,
    })
}

#[test]
fn schedule_stamps_converts_and_skips_overruns() {
    let now = Cell::new(10_000_000);
    let mut fe = [
        Fake {
            now: &now,
            reading: linearised(25.0),
        },
        Fake {
            now: &now,
            // type T junction at 100 °C read by a meter at 20 °C: E(100) − E(20) = 4.279 − 0.790 mV
            reading: Ok(Reading {
                measurement: Measurement::Emf {
                    emf_uv: 3_489.0,
                    thermocouple: ThermocoupleType::T,
                },
                cold_junction_c: 20.0,
                faults: Faults::TC_HIGH, // a threshold flag: reported, not fatal
            }),
        },
        Fake {
            now: &now,
            reading: Err("bus"),
        },
    ];
    let mut acq = Acquisition::<3>::new(1_000_000);
    let mut sink = Collect::default();
    let mut clock = Clock(&now);

    let round = acq.poll(&mut fe, &mut clock, &mut Delay, &mut sink).unwrap();
    assert_eq!(round.due_us, 10_000_000);
    assert_eq!(round.results.len(), 3);
    assert_eq!(round.results[2], Err(ChannelError::FrontEnd("bus")));
    // each channel stamped after its own read (1 ms each)
    assert_eq!(sink.0.len(), 2);
    assert_eq!(sink.0[0].t_us, 10_001_000);
    assert_eq!(sink.0[1].t_us, 10_002_000);
    assert!((sink.0[0].temperature_k - 298.15).abs() < 1e-4);
    // 3.489 mV + E_T(20 °C) = 4.279 mV → 100.0 °C (NIST table rounding: ±0.02 °C)
    assert!(
        (sink.0[1].temperature_k - 373.15).abs() < 0.03,
        "{}",
        sink.0[1].temperature_k
    );
    assert_eq!(sink.0[1].faults, Faults::TC_HIGH);
    assert_eq!(sink.0[1].channel, 1);
    assert!((sink.0[1].t_s() - 10.002).abs() < 1e-12);

    // not due yet
    now.set(10_900_000);
    assert!(acq.poll(&mut fe, &mut clock, &mut Delay, &mut sink).is_none());
    // due exactly
    now.set(11_000_000);
    assert_eq!(
        acq.poll(&mut fe, &mut clock, &mut Delay, &mut sink).unwrap().due_us,
        11_000_000
    );
    // 2.5 periods late: the 12 s round is missed, the latest due one (13 s) runs, the next is due at 14 s
    now.set(13_500_000);
    let r = acq.poll(&mut fe, &mut clock, &mut Delay, &mut sink).unwrap();
    assert_eq!(r.due_us, 13_000_000);
    assert_eq!(acq.missed_rounds(), 1);
    assert_eq!(acq.next_due_us(), Some(14_000_000));
    assert_eq!(acq.rounds(), 3);
}

#[test]
fn invalidating_faults_and_conversion_errors_are_not_delivered() {
    let now = Cell::new(0);
    let mut fe = [
        Fake {
            now: &now,
            reading: Ok(Reading {
                measurement: Measurement::Linearised { hot_junction_c: 2047.0 },
                cold_junction_c: 20.0,
                faults: Faults(Faults::OPEN.0 | Faults::TC_RANGE.0),
            }),
        },
        Fake {
            now: &now,
            reading: Ok(Reading {
                measurement: Measurement::Emf {
                    emf_uv: 90_000.0, // 90 mV: beyond type K
                    thermocouple: ThermocoupleType::K,
                },
                cold_junction_c: 20.0,
                faults: Faults::NONE,
            }),
        },
    ];
    let mut acq = Acquisition::<2>::new(1);
    let mut sink = Collect::default();
    let r = acq.poll(&mut fe, &mut Clock(&now), &mut Delay, &mut sink).unwrap();
    assert!(sink.0.is_empty());
    assert_eq!(
        r.results[0],
        Err(ChannelError::Fault(Faults(Faults::OPEN.0 | Faults::TC_RANGE.0)))
    );
    assert!(matches!(
        r.results[1],
        Err(ChannelError::Conversion(
            thermatt::thermocouple::ThermocoupleError::EmfOutOfRange { .. }
        ))
    ));
}
