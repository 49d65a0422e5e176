//! MAX31856 precision thermocouple-to-digital converter with linearisation (Maxim Integrated, datasheet
//! 19-7373 Rev 0). SPI mode 1 or 3, up to 5 MHz; address byte first, bit 7 set for a write, auto-increment.
//!
//! Typestate follows the chip's conversion modes (CR0.CMODE): [`OneShot`] ("normally off", the power-on mode) and
//! [`Continuous`] (automatic conversion every ≈ 100 ms). [`Max31856::configure`] exists in one-shot mode only,
//! because the datasheet forbids changing the 50/60 Hz notch while converting automatically (CR0 bit 0
//! description). A failed mode change hands the device back in [`ModeChangeError`].

use core::marker::PhantomData;

use embedded_hal::delay::DelayNs;
use embedded_hal::spi::{Operation, SpiDevice};

use crate::frontend::{Faults, Measurement, Reading, ThermocoupleFrontEnd};

/// Register addresses and bit fields (datasheet "Register Memory Map and Descriptions" and the register
/// description tables that follow it).
pub mod reg {
    /// Bit 7 of the address byte selects a write (datasheet "Serial Interface").
    pub const WRITE: u8 = 0x80;
    /// Configuration 0 (00h): CMODE, 1SHOT, OCFAULT[1:0], CJ, FAULT, FAULTCLR, 50/60 Hz.
    pub const CR0: u8 = 0x00;
    /// Configuration 1 (01h): AVGSEL[2:0] (bits 6:4), TC TYPE[3:0] (bits 3:0).
    pub const CR1: u8 = 0x01;
    /// Fault mask (02h).
    pub const MASK: u8 = 0x02;
    /// Cold-junction temperature, high byte (0Ah); 0Bh is the low byte.
    pub const CJTH: u8 = 0x0A;
    /// Linearised thermocouple temperature, byte 2 (0Ch); 0Dh and 0Eh follow.
    pub const LTCBH: u8 = 0x0C;
    /// Fault status (0Fh).
    pub const SR: u8 = 0x0F;
    /// Number of registers (00h–0Fh).
    pub const COUNT: usize = 16;

    /// CR0 bit 7: automatic conversion mode.
    pub const CR0_CMODE: u8 = 1 << 7;
    /// CR0 bit 6: one-shot conversion request; the chip clears it when the conversion completes.
    pub const CR0_1SHOT: u8 = 1 << 6;
    /// CR0 bits 5:4: open-circuit fault detection.
    pub const CR0_OCFAULT_SHIFT: u8 = 4;
    /// CR0 bit 3: 1 disables the internal cold-junction sensor.
    pub const CR0_CJ_DISABLE: u8 = 1 << 3;
    /// CR0 bit 2: 1 selects interrupt fault mode (0: comparator mode).
    pub const CR0_FAULT_INTERRUPT: u8 = 1 << 2;
    /// CR0 bit 1: clears the fault status in interrupt mode.
    pub const CR0_FAULTCLR: u8 = 1 << 1;
    /// CR0 bit 0: 1 selects the 50 Hz notch (0: 60 Hz).
    pub const CR0_50HZ: u8 = 1 << 0;
    /// CR1 bits 6:4: averaging.
    pub const CR1_AVGSEL_SHIFT: u8 = 4;

    /// Power-on value of CR0 (memory map default).
    pub const CR0_DEFAULT: u8 = 0x00;
    /// Power-on value of CR1 (memory map default): 1 sample, type K.
    pub const CR1_DEFAULT: u8 = 0x03;
}

/// Errors of the MAX31856 driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Error<E> {
    /// The SPI bus (or chip select) failed.
    Comm(E),
    /// A one-shot conversion had not completed after the conversion time: CR0.1SHOT still set.
    NotReady {
        /// The CR0 value read back.
        cr0: u8,
    },
}

impl<E> From<E> for Error<E> {
    fn from(e: E) -> Self {
        Error::Comm(e)
    }
}

/// A failed mode change: the error and the device, unchanged in its previous mode.
#[derive(Debug)]
pub struct ModeChangeError<E, DEV> {
    /// What went wrong.
    pub error: Error<E>,
    /// The device, still in its previous mode.
    pub device: DEV,
}

/// Thermocouple type (CR1 TC TYPE[3:0]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum TcType {
    /// Type B (0000).
    B = 0,
    /// Type E (0001).
    E = 1,
    /// Type J (0010).
    J = 2,
    /// Type K (0011), the power-on default.
    K = 3,
    /// Type N (0100).
    N = 4,
    /// Type R (0101).
    R = 5,
    /// Type S (0110).
    S = 6,
    /// Type T (0111).
    T = 7,
}

/// Samples averaged per conversion (CR1 AVGSEL[2:0]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Averaging {
    /// 1 sample (000).
    One = 0,
    /// 2 samples (001).
    Two = 1,
    /// 4 samples (010).
    Four = 2,
    /// 8 samples (011).
    Eight = 3,
    /// 16 samples (100).
    Sixteen = 4,
}

impl Averaging {
    /// The number of samples.
    pub const fn samples(self) -> u32 {
        1 << (self as u32)
    }
}

/// Mains rejection notch (CR0 bit 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum MainsFilter {
    /// Reject 50 Hz and harmonics.
    Hz50,
    /// Reject 60 Hz and harmonics (power-on default).
    Hz60,
}

/// Open-circuit detection (CR0 OCFAULT[1:0]; datasheet "Open-Circuit Fault Detection").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum OpenCircuitDetection {
    /// Disabled (00).
    Disabled = 0,
    /// Enabled, source resistance < 5 kΩ (01).
    Enabled = 1,
    /// Enabled, 5 kΩ < R_S < 40 kΩ, time constant < 2 ms (10).
    HighResistanceFast = 2,
    /// Enabled, 5 kΩ < R_S < 40 kΩ, time constant > 2 ms (11).
    HighResistanceSlow = 3,
}

/// Measurement configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Config {
    /// Thermocouple type.
    pub thermocouple: TcType,
    /// Averaging.
    pub averaging: Averaging,
    /// Mains notch.
    pub filter: MainsFilter,
    /// Open-circuit detection.
    pub open_circuit: OpenCircuitDetection,
}

impl Default for Config {
    /// Type K, 1 sample, 50 Hz notch, open-circuit detection for R_S < 5 kΩ.
    fn default() -> Self {
        Config {
            thermocouple: TcType::K,
            averaging: Averaging::One,
            filter: MainsFilter::Hz50,
            open_circuit: OpenCircuitDetection::Enabled,
        }
    }
}

impl Config {
    /// CR0 and CR1 for this configuration (cold-junction sensor on, comparator fault mode, no conversion).
    pub const fn registers(&self) -> (u8, u8) {
        let mut cr0 = (self.open_circuit as u8) << reg::CR0_OCFAULT_SHIFT;
        if matches!(self.filter, MainsFilter::Hz50) {
            cr0 |= reg::CR0_50HZ;
        }
        let cr1 = ((self.averaging as u8) << reg::CR1_AVGSEL_SHIFT) | self.thermocouple as u8;
        (cr0, cr1)
    }

    /// The longest one-shot conversion time (µs): 185 ms at 50 Hz or 155 ms at 60 Hz for one sample, plus
    /// 40 ms (50 Hz) or 33.33 ms (60 Hz) per additional averaged sample (datasheet Electrical Characteristics,
    /// "Conversion Time (Normally Off Mode, One-Shot)", maximum, with its note on averaging).
    pub const fn conversion_time_us(&self) -> u32 {
        let extra = self.averaging.samples() - 1;
        match self.filter {
            MainsFilter::Hz50 => 185_000 + extra * 40_000,
            MainsFilter::Hz60 => 155_000 + extra * 33_334,
        }
    }
}

/// Raw cold-junction temperature, CJTH:CJTL (datasheet "Cold-Junction Temperature Register"): 14-bit two's complement, left-justified, 2⁻⁶ °C/LSB.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RawColdJunction(pub u16);

impl RawColdJunction {
    /// °C.
    pub fn celsius(self) -> f32 {
        // arithmetic shift keeps the sign: 14 significant bits
        f32::from((self.0 as i16) >> 2) * (1.0 / 64.0)
    }
}

/// Raw linearised thermocouple temperature, LTCBH:LTCBM:LTCBL (datasheet "Linearized TC Temperature Register"): 19-bit two's complement,
/// left-justified in 24 bits, 2⁻⁷ °C/LSB.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RawThermocouple(pub u32);

impl RawThermocouple {
    /// °C.
    pub fn celsius(self) -> f32 {
        // place the 24 bits at the top of an i32, then shift the 19 significant bits down with sign
        let v = ((self.0 << 8) as i32) >> 13;
        v as f32 * (1.0 / 128.0)
    }
}

/// Fault status register (0Fh, datasheet "Fault Status Register"); its bits are [`Faults`]' bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FaultStatus(pub u8);

impl FaultStatus {
    /// The fault flags.
    pub const fn faults(self) -> Faults {
        Faults(self.0)
    }
}

/// One read of the result registers 0Ah–0Fh in a single burst.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Temperatures {
    /// Cold junction.
    pub cold_junction: RawColdJunction,
    /// Linearised thermocouple.
    pub thermocouple: RawThermocouple,
    /// Fault status at the time of the read.
    pub status: FaultStatus,
}

/// Typestate: normally-off mode, conversions on request (power-on mode).
#[derive(Debug)]
pub struct OneShot;
/// Typestate: automatic conversion mode.
#[derive(Debug)]
pub struct Continuous;

/// MAX31856 driver.
#[derive(Debug)]
pub struct Max31856<SPI, MODE> {
    spi: SPI,
    config: Config,
    cr0: u8,
    _mode: PhantomData<MODE>,
}

impl<SPI: SpiDevice> Max31856<SPI, OneShot> {
    /// Takes the SPI device of a chip in its power-on state (one-shot mode, CR0 = 00h, CR1 = 03h). No bus
    /// traffic; call [`Max31856::configure`] next.
    pub fn new(spi: SPI) -> Self {
        Max31856 {
            spi,
            config: Config {
                thermocouple: TcType::K,
                averaging: Averaging::One,
                filter: MainsFilter::Hz60,
                open_circuit: OpenCircuitDetection::Disabled,
            },
            cr0: reg::CR0_DEFAULT,
            _mode: PhantomData,
        }
    }

    /// Writes CR0 and CR1 in one burst (address 80h, auto-increment).
    pub fn configure(&mut self, config: Config) -> Result<(), Error<SPI::Error>> {
        let (cr0, cr1) = config.registers();
        self.spi.write(&[reg::WRITE | reg::CR0, cr0, cr1])?;
        self.cr0 = cr0;
        self.config = config;
        Ok(())
    }

    /// Requests one conversion (sets CR0.1SHOT). The result is ready after [`Config::conversion_time_us`].
    pub fn trigger(&mut self) -> Result<(), Error<SPI::Error>> {
        self.spi.write(&[reg::WRITE | reg::CR0, self.cr0 | reg::CR0_1SHOT])?;
        Ok(())
    }

    /// Whether the requested conversion has completed (CR0.1SHOT cleared by the chip).
    pub fn conversion_done(&mut self) -> Result<bool, Error<SPI::Error>> {
        Ok(self.read_register(reg::CR0)? & reg::CR0_1SHOT == 0)
    }

    /// Switches to automatic conversion (sets CR0.CMODE). On a bus error the device is handed back.
    pub fn into_continuous(mut self) -> Result<Max31856<SPI, Continuous>, ModeChangeError<SPI::Error, Self>> {
        let cr0 = self.cr0 | reg::CR0_CMODE;
        match self.spi.write(&[reg::WRITE | reg::CR0, cr0]) {
            Ok(()) => Ok(Max31856 {
                spi: self.spi,
                config: self.config,
                cr0,
                _mode: PhantomData,
            }),
            Err(e) => Err(ModeChangeError {
                error: Error::Comm(e),
                device: self,
            }),
        }
    }
}

impl<SPI: SpiDevice> Max31856<SPI, Continuous> {
    /// Back to normally-off mode (clears CR0.CMODE). On a bus error the device is handed back.
    pub fn into_one_shot(mut self) -> Result<Max31856<SPI, OneShot>, ModeChangeError<SPI::Error, Self>> {
        let cr0 = self.cr0 & !reg::CR0_CMODE;
        match self.spi.write(&[reg::WRITE | reg::CR0, cr0]) {
            Ok(()) => Ok(Max31856 {
                spi: self.spi,
                config: self.config,
                cr0,
                _mode: PhantomData,
            }),
            Err(e) => Err(ModeChangeError {
                error: Error::Comm(e),
                device: self,
            }),
        }
    }
}

impl<SPI: SpiDevice, MODE> Max31856<SPI, MODE> {
    /// The configuration last written.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Reads one register.
    pub fn read_register(&mut self, address: u8) -> Result<u8, Error<SPI::Error>> {
        let mut buf = [0u8; 1];
        self.spi
            .transaction(&mut [Operation::Write(&[address & !reg::WRITE]), Operation::Read(&mut buf)])?;
        let [value] = buf;
        Ok(value)
    }

    /// Writes one register.
    pub fn write_register(&mut self, address: u8, value: u8) -> Result<(), Error<SPI::Error>> {
        self.spi.write(&[reg::WRITE | address, value])?;
        if address == reg::CR0 {
            self.cr0 = value & !(reg::CR0_1SHOT | reg::CR0_FAULTCLR);
        }
        Ok(())
    }

    /// Reads the cold-junction temperature, the linearised temperature and the fault status in one burst
    /// (0Ah–0Fh).
    pub fn read_temperatures(&mut self) -> Result<Temperatures, Error<SPI::Error>> {
        let mut b = [0u8; 6];
        self.spi
            .transaction(&mut [Operation::Write(&[reg::CJTH]), Operation::Read(&mut b)])?;
        let [cjth, cjtl, b2, b1, b0, sr] = b;
        Ok(Temperatures {
            cold_junction: RawColdJunction(u16::from_be_bytes([cjth, cjtl])),
            thermocouple: RawThermocouple(u32::from_be_bytes([0, b2, b1, b0])),
            status: FaultStatus(sr),
        })
    }

    /// Reads the fault status register.
    pub fn read_fault_status(&mut self) -> Result<FaultStatus, Error<SPI::Error>> {
        self.read_register(reg::SR).map(FaultStatus)
    }

    /// Clears latched faults (CR0.FAULTCLR; meaningful in interrupt fault mode).
    pub fn clear_faults(&mut self) -> Result<(), Error<SPI::Error>> {
        self.spi.write(&[reg::WRITE | reg::CR0, self.cr0 | reg::CR0_FAULTCLR])?;
        Ok(())
    }

    /// Gives the SPI device back.
    pub fn release(self) -> SPI {
        self.spi
    }
}

fn reading(t: Temperatures) -> Reading {
    Reading {
        measurement: Measurement::Linearised {
            hot_junction_c: t.thermocouple.celsius(),
        },
        cold_junction_c: t.cold_junction.celsius(),
        faults: t.status.faults(),
    }
}

impl<SPI: SpiDevice> ThermocoupleFrontEnd for Max31856<SPI, OneShot> {
    type Error = Error<SPI::Error>;

    /// Triggers a conversion, waits the maximum conversion time, checks completion and reads the result.
    fn read<D: DelayNs>(&mut self, delay: &mut D) -> Result<Reading, Self::Error> {
        self.trigger()?;
        delay.delay_us(self.config.conversion_time_us());
        let cr0 = self.read_register(reg::CR0)?;
        if cr0 & reg::CR0_1SHOT != 0 {
            return Err(Error::NotReady { cr0 });
        }
        self.read_temperatures().map(reading)
    }
}

impl<SPI: SpiDevice> ThermocoupleFrontEnd for Max31856<SPI, Continuous> {
    type Error = Error<SPI::Error>;

    /// Reads the latest automatic conversion; `delay` is not used.
    fn read<D: DelayNs>(&mut self, _delay: &mut D) -> Result<Reading, Self::Error> {
        self.read_temperatures().map(reading)
    }
}
