//! # thermatt-firmware
//!
//! The on-target side of thermatt: thermocouple front-end drivers on embedded-hal 1.0, the acquisition layer that
//! samples N channels on a schedule and hands timestamped temperatures to the estimator side, and (feature
//! `emulator`) an emulated MAX31856 and the compiled-in trace that the QEMU run replays.
//!
//! | module | owns |
//! |---|---|
//! | [`frontend`] | the [`ThermocoupleFrontEnd`] trait (embedded-hal 1.0 has no ADC trait), readings and fault flags |
//! | [`drivers::max31856`] | MAX31856 linearising thermocouple converter over `SpiDevice` |
//! | [`drivers::ads1118`] | ADS1118 16-bit ΔΣ ADC over `SpiDevice`, NIST conversion through the core |
//! | [`acquisition`] | the sampling schedule, the monotonic µs clock, timestamped per-channel samples, the sink |
//! | `emulator` | (feature) the emulated MAX31856 `SpiDevice`, a simulated clock, the fixture trace |
//! | `demo` | (feature) the on-target scenario shared by the QEMU binary and its host-side check |
//! | `cost` | (feature) the issue-12 cost scenario (weighted snapshot, verdict, window fits) of `thermatt-qemu-confidence` |
//!
//! The physics stays in the core crate ([`thermatt`]): these modules move bytes, convert units and schedule.
//!
//! Temperatures are °C at the chip interfaces (as the datasheets give them) and kelvin from the acquisition layer
//! on (as the core expects); time is µs from the application's monotonic clock.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]
#![cfg_attr(
    not(test),
    warn(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)
)]

pub mod acquisition;
pub mod drivers;
pub mod frontend;

#[cfg(feature = "emulator")]
pub mod cost;
#[cfg(feature = "emulator")]
pub mod demo;
#[cfg(feature = "emulator")]
pub mod emulator;

pub use acquisition::{Acquisition, ChannelError, ChannelSample, MonotonicClock, Round, TemperatureSink};
pub use frontend::{Faults, Measurement, Reading, ThermocoupleFrontEnd};

/// 0 °C in kelvin.
pub const ZERO_CELSIUS_K: f32 = 273.15;
