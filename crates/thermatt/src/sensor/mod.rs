//! Sensor plates: materials, coatings, presets and the forward thermal models (§1.1, §4.2).
//!
//! * [`material`], [`coating`], [`preset`]: what a plate is made of, cited to Tables 4.9–4.11.
//! * [`lumped`]: the isothermal plate (1.2), d ρ c(T) dT/dτ = q_abs,ext − ε σ T⁴ − h (T − T_s).
//! * [`slab`]: the plate with conduction through its thickness (1.4)–(1.7), nonlinear λ(T), c(T),
//!   Crank–Nicolson in time on an N-node finite-volume grid.
//!
//! Temperatures are kelvin, fluxes W/m², lengths metres, time seconds. The absorbed flux q_abs,ext that drives the
//! models excludes the plate's own emission, as in (1.12); the models subtract ε σ T⁴ themselves.
//!
//! The optional back-face leak h (T_back − T_s), with h = G / A, is an addition to (1.2) and (1.7) (see
//! `docs/DEVIATIONS.sensor.md`); with G = 0 the printed equations are recovered exactly.

use core::fmt;

pub mod coating;
pub mod lumped;
pub mod material;
pub mod preset;
pub mod slab;

pub use coating::Coating;
pub use lumped::LumpedPlate;
pub use material::{Material, Property};
pub use preset::{drtp1, drtp2, SensorSpec, Thermocouples};
pub use slab::{Slab, SlabModel};

/// The Stefan–Boltzmann constant σ (W/(m²·K⁴)), CODATA 2018 exact value.
pub const STEFAN_BOLTZMANN_W_M2K4: f64 = 5.670_374_419e-8;

/// Errors of the sensor module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensorError {
    /// Thickness, side or density is not a positive finite number.
    InvalidGeometry {
        /// Thickness as given (m).
        thickness_m: f64,
        /// Side as given (m).
        side_m: f64,
        /// Density as given (kg/m³).
        density_kg_m3: f64,
    },
    /// The emissivity is outside [0, 1].
    InvalidEmissivity {
        /// Emissivity as given.
        emissivity: f64,
    },
    /// The leak conductance is negative or non-finite, or the structure temperature is not positive.
    InvalidLeak {
        /// Conductance as given (W/K).
        conductance_w_k: f64,
        /// Structure temperature as given (K).
        structure_temp_k: f64,
    },
    /// A grid needs at least one node (two for a temperature profile).
    InvalidGrid {
        /// Number of nodes requested.
        nodes: usize,
    },
    /// A time step is not positive and finite.
    InvalidTimeStep {
        /// Step as given (s).
        dt_s: f64,
    },
    /// An input (flux or temperature) is NaN or infinite.
    NonFiniteInput {
        /// The offending value.
        value: f64,
    },
    /// A temperature is not positive (kelvin).
    NonPositiveTemperature {
        /// The offending temperature (K).
        temp_k: f64,
    },
    /// The discrete system became singular or produced a non-finite temperature.
    NumericalFailure {
        /// Node index where it was detected.
        node: usize,
    },
}

impl fmt::Display for SensorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SensorError::InvalidGeometry {
                thickness_m,
                side_m,
                density_kg_m3,
            } => write!(
                f,
                "invalid plate: thickness {thickness_m} m, side {side_m} m, density {density_kg_m3} kg/m³"
            ),
            SensorError::InvalidEmissivity { emissivity } => write!(f, "emissivity {emissivity} outside [0, 1]"),
            SensorError::InvalidLeak {
                conductance_w_k,
                structure_temp_k,
            } => write!(
                f,
                "invalid leak: conductance {conductance_w_k} W/K, structure temperature {structure_temp_k} K"
            ),
            SensorError::InvalidGrid { nodes } => write!(f, "invalid grid: {nodes} nodes"),
            SensorError::InvalidTimeStep { dt_s } => write!(f, "invalid time step {dt_s} s"),
            SensorError::NonFiniteInput { value } => write!(f, "non-finite input {value}"),
            SensorError::NonPositiveTemperature { temp_k } => write!(f, "non-positive temperature {temp_k} K"),
            SensorError::NumericalFailure { node } => write!(f, "numerical failure at node {node}"),
        }
    }
}

pub(crate) fn as_f64<T: nalgebra::RealField + Copy>(x: T) -> f64 {
    // `to_subset` never fails for f32/f64; NaN maps to NaN.
    x.to_subset().unwrap_or(f64::NAN)
}
