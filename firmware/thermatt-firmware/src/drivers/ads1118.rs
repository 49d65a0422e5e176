//! ADS1118 16-bit ΔΣ ADC with internal temperature sensor (Texas Instruments, datasheet SBAS457). SPI mode 1
//! (CPOL = 0, CPHA = 1), up to 4 MHz; every 16-bit frame shifts a new configuration in on DIN while the
//! previous conversion result shifts out on DOUT ("16-Bit Data Transmission Cycle").
//!
//! Thermocouple use: the differential input at the ±0.256 V range (7.8125 µV/LSB) measures the EMF, and the
//! internal temperature sensor (0.03125 °C/LSB) measures the cold junction, which must be the chip's own
//! package (terminals thermally tied to it). The EMF goes through the core's NIST functions
//! ([`crate::Reading::hot_junction_c`]).
//!
//! The driver uses single-shot conversions only: the thermocouple and the temperature sensor alternate, and
//! continuous mode would need the multiplexer switched mid-stream anyway; so there is no mode typestate here.

use embedded_hal::delay::DelayNs;
use embedded_hal::spi::SpiDevice;
use thermatt::thermocouple::ThermocoupleType;

use crate::frontend::{Faults, Measurement, Reading, ThermocoupleFrontEnd};

/// Config register fields (datasheet "Register Map", "Config Register" field descriptions).
pub mod reg {
    /// Bit 15: start a single-shot conversion.
    pub const SS: u16 = 1 << 15;
    /// Bits 14:12: input multiplexer.
    pub const MUX_SHIFT: u16 = 12;
    /// Bits 11:9: programmable gain (full-scale range).
    pub const PGA_SHIFT: u16 = 9;
    /// Bit 8: 1 = power-down single-shot mode (default), 0 = continuous.
    pub const MODE_SINGLE_SHOT: u16 = 1 << 8;
    /// Bits 7:5: data rate.
    pub const DR_SHIFT: u16 = 5;
    /// Bit 4: 1 = internal temperature sensor, 0 = ADC.
    pub const TS_MODE: u16 = 1 << 4;
    /// Bit 3: DOUT/DRDY pull-up enabled (default).
    pub const PULL_UP_EN: u16 = 1 << 3;
    /// Bits 2:1 = 01: valid data, update the config register. 00/10/11 make the frame a read-only "NOP".
    pub const NOP_VALID: u16 = 0b01 << 1;
    /// Bit 0: reserved, writes as 1 (as in the default).
    pub const RESERVED: u16 = 1;
    /// Power-on config (Config Register reset value): 058Bh.
    pub const DEFAULT: u16 = 0x058B;
    /// A frame that changes nothing (NOP = 00): clocks out the last result.
    pub const READ_ONLY: u16 = 0x0000;
    /// PGA code of the ±0.256 V range (101; 110 and 111 are the same).
    pub const PGA_0V256: u16 = 0b101;
    /// Full-scale of the ±0.256 V range (µV).
    pub const FSR_0V256_UV: f32 = 256_000.0;
    /// Temperature sensor resolution (°C/LSB of the 14-bit left-justified result, §8.3.5).
    pub const TS_C_PER_LSB: f32 = 0.031_25;
}

/// Errors of the ADS1118 driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Error<E> {
    /// The SPI bus (or chip select) failed.
    Comm(E),
}

impl<E> From<E> for Error<E> {
    fn from(e: E) -> Self {
        Error::Comm(e)
    }
}

/// Differential input pair (MUX[2:0] 000–011, Config Register).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Input {
    /// AIN0 − AIN1 (000, default).
    Ain0Ain1 = 0,
    /// AIN0 − AIN3 (001).
    Ain0Ain3 = 1,
    /// AIN1 − AIN3 (010).
    Ain1Ain3 = 2,
    /// AIN2 − AIN3 (011).
    Ain2Ain3 = 3,
}

/// Data rate (DR[2:0], Config Register).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum DataRate {
    /// 8 SPS (000).
    Sps8 = 0,
    /// 16 SPS (001).
    Sps16 = 1,
    /// 32 SPS (010).
    Sps32 = 2,
    /// 64 SPS (011).
    Sps64 = 3,
    /// 128 SPS (100, default).
    Sps128 = 4,
    /// 250 SPS (101).
    Sps250 = 5,
    /// 475 SPS (110).
    Sps475 = 6,
    /// 860 SPS (111).
    Sps860 = 7,
}

impl DataRate {
    /// Samples per second.
    pub const fn sps(self) -> u32 {
        match self {
            DataRate::Sps8 => 8,
            DataRate::Sps16 => 16,
            DataRate::Sps32 => 32,
            DataRate::Sps64 => 64,
            DataRate::Sps128 => 128,
            DataRate::Sps250 => 250,
            DataRate::Sps475 => 475,
            DataRate::Sps860 => 860,
        }
    }

    /// The wait for one single-shot conversion (µs): 1/DR plus 10 % for the internal oscillator's tolerance
    /// (datasheet Electrical Characteristics, "Data rate variation ±10 %"), plus 50 µs for wake-up.
    pub const fn conversion_time_us(self) -> u32 {
        1_100_000 / self.sps() + 50
    }
}

/// Raw conversion result: 16-bit two's complement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RawCode(pub u16);

impl RawCode {
    /// The signed code.
    pub const fn value(self) -> i16 {
        self.0 as i16
    }

    /// Full-scale codes (7FFFh, 8000h) mean the input is outside the range (e.g. an open thermocouple pulled
    /// to a rail by bias resistors).
    pub const fn saturated(self) -> bool {
        self.0 == 0x7FFF || self.0 == 0x8000
    }

    /// The input voltage at the ±0.256 V range (µV): code · 256 mV / 2¹⁵.
    pub fn microvolts_0v256(self) -> f32 {
        f32::from(self.value()) * (reg::FSR_0V256_UV / 32_768.0)
    }

    /// The internal temperature sensor's result (°C): 14-bit left-justified, 0.03125 °C/LSB (datasheet "Temperature Sensor", 14-bit data format table).
    pub fn sensor_celsius(self) -> f32 {
        f32::from(self.value() >> 2) * reg::TS_C_PER_LSB
    }
}

/// Measurement configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Config {
    /// The thermocouple's input pair.
    pub input: Input,
    /// Data rate (lower is quieter: 8 SPS gives the best 50/60 Hz rejection).
    pub data_rate: DataRate,
    /// Thermocouple type for the NIST conversion.
    pub thermocouple: ThermocoupleType,
}

impl Config {
    /// The config word that starts a thermocouple conversion at ±0.256 V.
    pub const fn thermocouple_word(&self) -> u16 {
        reg::SS
            | ((self.input as u16) << reg::MUX_SHIFT)
            | (reg::PGA_0V256 << reg::PGA_SHIFT)
            | reg::MODE_SINGLE_SHOT
            | ((self.data_rate as u16) << reg::DR_SHIFT)
            | reg::PULL_UP_EN
            | reg::NOP_VALID
            | reg::RESERVED
    }

    /// The config word that starts an internal temperature-sensor conversion.
    pub const fn sensor_word(&self) -> u16 {
        self.thermocouple_word() | reg::TS_MODE
    }
}

/// ADS1118 driver.
#[derive(Debug)]
pub struct Ads1118<SPI> {
    spi: SPI,
    config: Config,
}

impl<SPI: SpiDevice> Ads1118<SPI> {
    /// Takes the SPI device; no bus traffic (the first conversion writes the configuration).
    pub fn new(spi: SPI, config: Config) -> Self {
        Ads1118 { spi, config }
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// One 16-bit frame: shifts `word` in, returns the previous result.
    pub fn exchange(&mut self, word: u16) -> Result<RawCode, Error<SPI::Error>> {
        let mut buf = word.to_be_bytes();
        self.spi.transfer_in_place(&mut buf)?;
        Ok(RawCode(u16::from_be_bytes(buf)))
    }

    /// Gives the SPI device back.
    pub fn release(self) -> SPI {
        self.spi
    }
}

impl<SPI: SpiDevice> ThermocoupleFrontEnd for Ads1118<SPI> {
    type Error = Error<SPI::Error>;

    /// Three frames: start the thermocouple conversion; after the conversion time read it while starting the
    /// temperature-sensor conversion; after another conversion time read that with a no-update frame.
    fn read<D: DelayNs>(&mut self, delay: &mut D) -> Result<Reading, Self::Error> {
        let wait = self.config.data_rate.conversion_time_us();
        self.exchange(self.config.thermocouple_word())?;
        delay.delay_us(wait);
        let tc = self.exchange(self.config.sensor_word())?;
        delay.delay_us(wait);
        let cj = self.exchange(reg::READ_ONLY)?;
        let mut faults = Faults::NONE;
        if tc.saturated() {
            faults = Faults(faults.0 | Faults::TC_RANGE.0);
        }
        let cold_junction_c = cj.sensor_celsius();
        if !(-55.0..=125.0).contains(&cold_junction_c) {
            faults = Faults(faults.0 | Faults::CJ_RANGE.0);
        }
        Ok(Reading {
            measurement: Measurement::Emf {
                emf_uv: tc.microvolts_0v256(),
                thermocouple: self.config.thermocouple,
            },
            cold_junction_c,
            faults,
        })
    }
}
