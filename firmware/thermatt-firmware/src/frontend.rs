//! The front-end abstraction: one thermocouple channel that yields a temperature reading.
//!
//! **Why our own trait.** embedded-hal 1.0 deliberately has no ADC trait (the 0.2 `adc::OneShot` was removed
//! because no single shape fits one-shot, continuous, multiplexed and linearising converters). A thermocouple
//! channel needs little: trigger-and-read with a delay the application supplies, returning either a temperature
//! the chip already linearised (MAX31856) or a raw EMF plus a cold-junction temperature that the host-side maths
//! converts (ADS1118, through the core's NIST functions), and the chip's fault flags. [`ThermocoupleFrontEnd`] is
//! exactly that.

use embedded_hal::delay::DelayNs;
use thermatt::thermocouple::{ThermocoupleError, ThermocoupleType};

/// Fault flags of a reading. The bit positions are the MAX31856's fault status register (datasheet "Fault Status
/// Register", 0Fh), which covers every fault either supported chip can report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Faults(pub u8);

impl Faults {
    /// No fault.
    pub const NONE: Faults = Faults(0);
    /// Thermocouple open circuit.
    pub const OPEN: Faults = Faults(1 << 0);
    /// Input over- or under-voltage (e.g. a short to a supply).
    pub const OVUV: Faults = Faults(1 << 1);
    /// Thermocouple temperature below the low threshold.
    pub const TC_LOW: Faults = Faults(1 << 2);
    /// Thermocouple temperature above the high threshold.
    pub const TC_HIGH: Faults = Faults(1 << 3);
    /// Cold-junction temperature below the low threshold.
    pub const CJ_LOW: Faults = Faults(1 << 4);
    /// Cold-junction temperature above the high threshold.
    pub const CJ_HIGH: Faults = Faults(1 << 5);
    /// Thermocouple reading outside the type's range (or, on an ADC, a saturated code).
    pub const TC_RANGE: Faults = Faults(1 << 6);
    /// Cold-junction reading outside −55…+125 °C.
    pub const CJ_RANGE: Faults = Faults(1 << 7);

    /// Whether every bit of `other` is set.
    pub const fn contains(self, other: Faults) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether no fault is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Faults that make the hot-junction temperature meaningless (open, over/under-voltage, out of range).
    pub const fn invalidates_reading(self) -> bool {
        self.0 & (Self::OPEN.0 | Self::OVUV.0 | Self::TC_RANGE.0 | Self::CJ_RANGE.0) != 0
    }
}

/// What a front-end measured on the hot junction.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Measurement {
    /// The chip linearised the thermocouple itself (with its own cold-junction compensation).
    Linearised {
        /// Hot-junction temperature (°C).
        hot_junction_c: f32,
    },
    /// A thermocouple EMF measured across terminals at the cold-junction temperature.
    Emf {
        /// The measured EMF, E(t) − E(t_cj) (µV).
        emf_uv: f32,
        /// The thermocouple type, for the NIST conversion.
        #[cfg_attr(feature = "defmt", defmt(Debug2Format))]
        thermocouple: ThermocoupleType,
    },
}

/// One reading of one channel.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Reading {
    /// The hot-junction measurement.
    pub measurement: Measurement,
    /// Cold-junction (terminal) temperature (°C).
    pub cold_junction_c: f32,
    /// Fault flags.
    pub faults: Faults,
}

impl Reading {
    /// The hot-junction temperature (°C): the chip's value, or E_total = E_meas + E(t_cj) inverted through the
    /// core's NIST ITS-90 functions (inverse polynomial + Newton, error ≪ 0.01 °C).
    pub fn hot_junction_c(&self) -> Result<f32, ThermocoupleError> {
        match self.measurement {
            Measurement::Linearised { hot_junction_c } => Ok(hot_junction_c),
            Measurement::Emf { emf_uv, thermocouple } => {
                thermocouple.compensated_temperature_c_f32(emf_uv * 1e-3, self.cold_junction_c)
            }
        }
    }
}

/// One thermocouple channel.
///
/// `read` performs one complete measurement: it starts whatever conversion the chip needs, waits with `delay`
/// (the application's `DelayNs`; a chip that converts continuously ignores it) and returns the result. Faults
/// the chip reports are data in [`Reading::faults`]; `Err` is for bus errors and protocol failures.
pub trait ThermocoupleFrontEnd {
    /// The error type (drivers use their `Error<E>`, which keeps the bus error).
    type Error;

    /// Measures once.
    fn read<D: DelayNs>(&mut self, delay: &mut D) -> Result<Reading, Self::Error>;
}
