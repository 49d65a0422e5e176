//! MAX31856 driver against exact bus transactions (embedded-hal-mock). Register values are the datasheet's data
//! format examples ("Linearized TC Temperature Register" and "Cold-Junction Temperature Register" tables).
#![cfg(not(target_os = "none"))]

use embedded_hal_mock::eh1::delay::{CheckedDelay, NoopDelay, Transaction as D};
use embedded_hal_mock::eh1::spi::{Mock, Transaction as T};
use thermatt_firmware::drivers::max31856::{
    Averaging, Config, Error, MainsFilter, Max31856, OpenCircuitDetection, RawColdJunction, RawThermocouple, TcType,
};
use thermatt_firmware::{Faults, Measurement, ThermocoupleFrontEnd};

fn write(bytes: &[u8]) -> [T<u8>; 3] {
    [
        T::transaction_start(),
        T::write_vec(bytes.to_vec()),
        T::transaction_end(),
    ]
}

fn read(address: u8, bytes: &[u8]) -> [T<u8>; 4] {
    [
        T::transaction_start(),
        T::write_vec(vec![address]),
        T::read_vec(bytes.to_vec()),
        T::transaction_end(),
    ]
}

#[test]
fn datasheet_temperature_formats() {
    // Linearised TC temperature, 19 bits left-justified in 0Ch–0Eh, 0.0078125 °C/LSB.
    for (bytes, c) in [
        (0x64_00_00, 1600.0),
        (0x06_40_00, 100.0),
        (0x01_90_00, 25.0),
        (0x00_00_20, 0.0078125),
        (0x00_00_00, 0.0),
        (0xFF_FF_E0, -0.0078125),
        (0xFF_F0_00, -1.0),
        (0xF0_60_00, -250.0),
    ] {
        assert_eq!(RawThermocouple(bytes).celsius(), c, "{bytes:#08x}");
    }
    // The 5 unused low bits do not matter.
    assert_eq!(RawThermocouple(0x06_40_1F).celsius(), 100.0);
    // Cold junction, 14 bits left-justified in 0Ah–0Bh, 0.015625 °C/LSB.
    for (bytes, c) in [
        (0x7F_FC, 127.984375),
        (0x64_00, 100.0),
        (0x19_00, 25.0),
        (0x00_04, 0.015625),
        (0x00_00, 0.0),
        (0xFF_FC, -0.015625),
        (0xEC_00, -20.0),
        (0xC9_00, -55.0),
    ] {
        assert_eq!(RawColdJunction(bytes).celsius(), c, "{bytes:#06x}");
    }
}

#[test]
fn configure_writes_cr0_and_cr1_in_one_burst() {
    let cfg = Config {
        thermocouple: TcType::T,
        averaging: Averaging::Four,
        filter: MainsFilter::Hz50,
        open_circuit: OpenCircuitDetection::Enabled,
    };
    // CR0 = OCFAULT 01 (bits 5:4) | 50 Hz (bit 0) = 11h; CR1 = AVGSEL 010 (bits 6:4) | type T 0111 = 27h.
    let mut spi = Mock::new(&write(&[0x80, 0x11, 0x27]));
    let mut dev = Max31856::new(spi.clone());
    dev.configure(cfg).unwrap();
    assert_eq!(*dev.config(), cfg);
    spi.done();
    assert_eq!(cfg.conversion_time_us(), 185_000 + 3 * 40_000);
}

#[test]
fn one_shot_read_triggers_waits_and_decodes() {
    let cfg = Config::default(); // K, 1 sample, 50 Hz, open-circuit detection 01: CR0 = 11h, CR1 = 03h
    let mut expectations = Vec::new();
    expectations.extend(write(&[0x80, 0x11, 0x03]));
    expectations.extend(write(&[0x80, 0x11 | 0x40])); // 1SHOT
    expectations.extend(read(0x00, &[0x11])); // 1SHOT cleared: done
                                              // CJ 25 °C, TC 100 °C, no fault
    expectations.extend(read(0x0A, &[0x19, 0x00, 0x06, 0x40, 0x00, 0x00]));
    let mut spi = Mock::new(&expectations);
    let mut delay = CheckedDelay::new(&[D::delay_us(185_000)]);
    let mut dev = Max31856::new(spi.clone());
    dev.configure(cfg).unwrap();
    let r = dev.read(&mut delay).unwrap();
    assert_eq!(r.measurement, Measurement::Linearised { hot_junction_c: 100.0 });
    assert_eq!(r.cold_junction_c, 25.0);
    assert_eq!(r.faults, Faults::NONE);
    assert_eq!(r.hot_junction_c().unwrap(), 100.0);
    spi.done();
    delay.done();
}

#[test]
fn one_shot_not_ready_is_an_error() {
    let mut expectations = Vec::new();
    expectations.extend(write(&[0x80, 0x40]));
    expectations.extend(read(0x00, &[0x40])); // still converting
    let mut spi = Mock::new(&expectations);
    let mut dev = Max31856::new(spi.clone());
    assert_eq!(dev.read(&mut NoopDelay::new()), Err(Error::NotReady { cr0: 0x40 }));
    spi.done();
}

#[test]
fn continuous_mode_and_fault_decoding() {
    let mut expectations = Vec::new();
    expectations.extend(write(&[0x80, 0x11, 0x03]));
    expectations.extend(write(&[0x80, 0x91])); // CMODE
                                               // open thermocouple: the chip reports OPEN (bit 0) and TC range (bit 6); the reading is still decoded
    expectations.extend(read(0x0A, &[0xEC, 0x00, 0x64, 0x00, 0x00, 0x41]));
    expectations.extend(read(0x0F, &[0x02])); // OVUV
    expectations.extend(write(&[0x80, 0x93])); // FAULTCLR, CMODE kept
    expectations.extend(write(&[0x80, 0x11])); // back to one-shot
    let mut spi = Mock::new(&expectations);
    let mut dev = Max31856::new(spi.clone());
    dev.configure(Config::default()).unwrap();
    let mut dev = dev.into_continuous().unwrap();
    let r = dev.read(&mut NoopDelay::new()).unwrap();
    assert!(r.faults.contains(Faults::OPEN) && r.faults.contains(Faults::TC_RANGE));
    assert!(r.faults.invalidates_reading());
    assert_eq!(r.cold_junction_c, -20.0);
    assert_eq!(dev.read_fault_status().unwrap().faults(), Faults::OVUV);
    dev.clear_faults().unwrap();
    let dev = dev.into_one_shot().unwrap();
    drop(dev.release());
    spi.done();
}

/// A bus whose first transaction fails and that records the bytes written afterwards.
#[derive(Debug)]
struct FlakySpi {
    failures: usize,
    written: Vec<Vec<u8>>,
}

impl embedded_hal::spi::ErrorType for FlakySpi {
    type Error = embedded_hal::spi::ErrorKind;
}

impl embedded_hal::spi::SpiDevice for FlakySpi {
    fn transaction(&mut self, ops: &mut [embedded_hal::spi::Operation<'_, u8>]) -> Result<(), Self::Error> {
        if self.failures > 0 {
            self.failures -= 1;
            return Err(embedded_hal::spi::ErrorKind::ModeFault);
        }
        for op in ops {
            if let embedded_hal::spi::Operation::Write(w) = op {
                self.written.push(w.to_vec());
            }
        }
        Ok(())
    }
}

#[test]
fn failed_mode_change_hands_the_device_back_with_the_bus_error() {
    let dev = Max31856::new(FlakySpi {
        failures: 1,
        written: Vec::new(),
    });
    let err = dev.into_continuous().unwrap_err();
    assert_eq!(err.error, Error::Comm(embedded_hal::spi::ErrorKind::ModeFault));
    // The device came back in one-shot mode with CR0 unchanged: a trigger writes 1SHOT without CMODE.
    let mut dev = err.device;
    dev.trigger().unwrap();
    assert_eq!(dev.release().written, vec![vec![0x80, 0x40]]);
}
