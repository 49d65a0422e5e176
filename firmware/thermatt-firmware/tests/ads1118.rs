//! ADS1118 driver against exact bus transactions (embedded-hal-mock). Codes follow the datasheet's data formats:
//! 16-bit two's complement at ±0.256 V (7.8125 µV/LSB) and the 14-bit temperature-sensor format (0.03125 °C/LSB,
//! "Temperature Sensor" data format table: 128 °C = 1000h, 25 °C = 0320h, −0.25 °C = 3FF8h, −40 °C = 3B00h).
#![cfg(not(target_os = "none"))]

use embedded_hal_mock::eh1::delay::{CheckedDelay, Transaction as D};
use embedded_hal_mock::eh1::spi::{Mock, Transaction as T};
use thermatt::thermocouple::ThermocoupleType;
use thermatt_firmware::drivers::ads1118::{Ads1118, Config, DataRate, Input, RawCode};
use thermatt_firmware::{Faults, Measurement, ThermocoupleFrontEnd};

fn frame(out: u16, back: u16) -> [T<u8>; 3] {
    [
        T::transaction_start(),
        T::transfer_in_place(out.to_be_bytes().to_vec(), back.to_be_bytes().to_vec()),
        T::transaction_end(),
    ]
}

#[test]
fn data_formats() {
    assert_eq!(RawCode(0x7FFF).microvolts_0v256(), 32767.0 * 7.8125);
    assert_eq!(RawCode(0x0001).microvolts_0v256(), 7.8125);
    assert_eq!(RawCode(0xFFFF).microvolts_0v256(), -7.8125);
    assert_eq!(RawCode(0x8000).microvolts_0v256(), -256_000.0);
    // temperature sensor: the 14-bit codes of the datasheet table, left-justified
    assert_eq!(RawCode(0x1000 << 2).sensor_celsius(), 128.0);
    assert_eq!(RawCode(0x0320 << 2).sensor_celsius(), 25.0);
    assert_eq!(RawCode(0x0008 << 2).sensor_celsius(), 0.25);
    assert_eq!(RawCode(0x3FF8 << 2).sensor_celsius(), -0.25);
    assert_eq!(RawCode(0x3B00 << 2).sensor_celsius(), -40.0);
}

#[test]
fn config_words() {
    let cfg = Config {
        input: Input::Ain0Ain1,
        data_rate: DataRate::Sps8,
        thermocouple: ThermocoupleType::K,
    };
    // SS | MUX 000 | PGA 101 | MODE 1 | DR 000 | TS 0 | PU 1 | NOP 01 | 1 = 1000 1011 0000 1011
    assert_eq!(cfg.thermocouple_word(), 0x8B0B);
    assert_eq!(cfg.sensor_word(), 0x8B1B);
    // the default word differs from ours only in SS, PGA (010 → 101) and DR (100 → 000)
    assert_eq!(
        0x058B ^ (cfg.thermocouple_word() & !0x8000),
        (0b111 << 9) | (0b100 << 5)
    );
    assert_eq!(DataRate::Sps8.conversion_time_us(), 137_550);
}

#[test]
fn reading_is_three_frames_with_the_conversion_waits() {
    let cfg = Config {
        input: Input::Ain0Ain1,
        data_rate: DataRate::Sps128,
        thermocouple: ThermocoupleType::K,
    };
    // A K junction at 100 °C with the chip at 25 °C: E_meas = E(100) − E(25) = 4.0962 − 0.9979 = 3.0983 mV
    // → 396.6 codes of 7.8125 µV; code 397 = 018Dh reads 3101.6 µV.
    let tc = cfg.thermocouple_word();
    let ts = cfg.sensor_word();
    let mut expectations = Vec::new();
    expectations.extend(frame(tc, 0x0000)); // stale result shifted out: ignored
    expectations.extend(frame(ts, 0x018D));
    expectations.extend(frame(0x0000, 0x0320 << 2));
    let mut spi = Mock::new(&expectations);
    let wait = DataRate::Sps128.conversion_time_us();
    assert_eq!(wait, 8_643);
    let mut delay = CheckedDelay::new(&[D::delay_us(wait), D::delay_us(wait)]);
    let mut adc = Ads1118::new(spi.clone(), cfg);
    let r = adc.read(&mut delay).unwrap();
    assert_eq!(
        r.measurement,
        Measurement::Emf {
            emf_uv: 397.0 * 7.8125,
            thermocouple: ThermocoupleType::K
        }
    );
    assert_eq!(r.cold_junction_c, 25.0);
    assert_eq!(r.faults, Faults::NONE);
    // Through the core's NIST functions: 3.1016 mV + E(25 °C) → 100.08 °C (one code is 0.19 °C at 100 °C).
    let t = r.hot_junction_c().unwrap();
    let expect = ThermocoupleType::K
        .compensated_temperature_c(397.0 * 7.8125e-3, 25.0)
        .unwrap() as f32;
    assert!((t - expect).abs() < 1e-4, "{t} vs {expect}");
    assert!((t - 100.0).abs() < 0.2, "{t}");
    drop(adc.release());
    spi.done();
    delay.done();
}

#[test]
fn saturated_code_is_flagged() {
    let cfg = Config {
        input: Input::Ain2Ain3,
        data_rate: DataRate::Sps860,
        thermocouple: ThermocoupleType::T,
    };
    let mut expectations = Vec::new();
    expectations.extend(frame(cfg.thermocouple_word(), 0x1234));
    expectations.extend(frame(cfg.sensor_word(), 0x7FFF));
    expectations.extend(frame(0x0000, 0x0320 << 2));
    let mut spi = Mock::new(&expectations);
    let mut adc = Ads1118::new(spi.clone(), cfg);
    let r = adc.read(&mut embedded_hal_mock::eh1::delay::NoopDelay::new()).unwrap();
    assert!(r.faults.contains(Faults::TC_RANGE) && r.faults.invalidates_reading());
    spi.done();
}
