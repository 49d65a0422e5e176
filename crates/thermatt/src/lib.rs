//! # thermatt
//!
//! Spacecraft attitude determination from the external heat fluxes absorbed by flat plate sensors on the
//! spacecraft's faces: direct sunlight, planet-reflected sunlight (albedo) and planet infrared.
//!
//! The method follows E. V. Chebakov's 2020 MAI dissertation ("Development of a method for determining the
//! angular position of a spacecraft from external heat fluxes"); equation numbers such as (1.73) in these docs
//! are the dissertation's own. Where the printed text is wrong we implement the corrected form; every such
//! departure is listed in `docs/DEVIATIONS.md`.
//!
//! The crate is `#![no_std]` and never allocates. Per-evaluation numerics are generic over
//! `T: RealField + Copy` so that the same source runs in f64 on the ground and in f32 on a Cortex-M4F.
//!
//! ## Layers (lower layers never import upper ones)
//!
//! | module | owns |
//! |---|---|
//! | [`frames`] | the attitude angles (ϑ, ψ, γ), the matrices A (1.14) and B (1.20), DCM and quaternion |
//! | [`orbit`] | Keplerian orbits from the dissertation's inputs, Kepler's equation, TLE orbits via SGP4 |
//! | [`time`] | UTC epochs (calendar ↔ Julian date), no_std |
//! | [`sun`] | the Sun direction: the dissertation's equinox model and a dated almanac model |
//! | [`planet`] | planet constants (Table 4.2) and their sources |
//! | [`shadow`] | the cylindrical-umbra shadow test (1.79) |
//! | [`epoch`] | one epoch's attitude-independent geometry: B, r̂, Ŝ, γ_S, θ₀, shadow, S |
//! | [`attitude`] | the least-squares problem (3.5), the conjugate-direction descent and random restarts |
//! | [`sensor`] | sensor plates: materials, coatings, presets, lumped (1.2) and 1-D (1.4–1.7) forward models |
//! | [`ihcp`] | online inverse heat conduction: absorbed flux (1.12) from plate temperatures |
//! | [`thermocouple`] | NIST ITS-90 types K and T, both directions, cold-junction compensation |
//! | [`filter`] | recursive attitude estimation: a multiplicative EKF on the flux measurements, with or without gyro |
//! | [`estimator`] | end to end: timestamped temperatures → fluxes → attitude, with channel health and warm starts |
//!
//! ## Units and conventions
//!
//! Angles are radians inside the crate, fluxes W/m², lengths metres unless a name says `_km`, time seconds.
//! See [`frames`] for the frame and quaternion conventions.
#![no_std]
#![cfg_attr(docsrs, feature(doc_cfg))]
// Keep no_std honest.
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]
// Input can reach every library path, so these are errors in CI (`-D warnings`); tests may unwrap.
#![cfg_attr(
    not(test),
    warn(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)
)]
// `!(x <= limit)` is the NaN-rejecting comparison this crate relies on; keep it readable as written.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod attitude;
pub mod epoch;
pub mod estimator;
pub mod filter;
pub mod flux;
pub mod frames;
pub mod ihcp;
pub mod integrity;
pub mod orbit;
pub mod planet;
pub mod sensor;
pub mod shadow;
pub mod sun;
pub mod thermocouple;
pub mod time;

pub use nalgebra;
