//! The epoch provider: where the spacecraft and the Sun are at an estimator time t (s).
//!
//! Estimator time is seconds from a reference instant chosen by the user (e.g. the start of a pass). The provider
//! maps it onto the orbit and the Sun model and builds the attitude-independent [`EpochGeometry`] and the flux
//! models' [`EpochContext`]. All of this is f64; only the context is converted to the evaluation precision.

use super::EstimatorError;
use crate::epoch::EpochGeometry;
use crate::flux::quadrature::NODES;
use crate::flux::{AlbedoModel, EpochContext, FluxEnvironment};
#[cfg(feature = "tle")]
use crate::orbit::TleOrbit;
use crate::orbit::{KeplerOrbit, OrbitState};
use crate::planet::Planet;
use crate::sun::{FluxDistance, SunModel};
use crate::time::UtcEpoch;
use nalgebra::RealField;

/// Seconds per day, for advancing the Sun models.
const SECONDS_PER_DAY: f64 = 86_400.0;

/// The orbit half of the provider.
// No heap: the SGP4 constants cannot be boxed, and one provider per estimator makes the size moot.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum OrbitSource {
    /// A Keplerian orbit (the dissertation's model, §1.3).
    Kepler {
        /// The orbit.
        orbit: KeplerOrbit,
        /// Time since the ascending node at estimator time 0 (s).
        time_since_node_at_zero_s: f64,
    },
    /// A TLE propagated by SGP4 (cargo feature `tle`, on by default).
    #[cfg(feature = "tle")]
    Tle {
        /// The TLE.
        orbit: TleOrbit,
        /// The UTC instant of estimator time 0.
        epoch_at_zero: UtcEpoch,
    },
}

/// The Sun half of the provider.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SunSource {
    /// The dissertation's equinox model: Δt days since the vernal equinox at estimator time 0, advancing with t.
    Equinox {
        /// Δt at estimator time 0 (days).
        days_since_vernal_equinox_at_zero: f64,
    },
    /// The dated almanac model (Earth only): the UTC instant of estimator time 0.
    Dated {
        /// The UTC instant of estimator time 0.
        epoch_at_zero: UtcEpoch,
    },
}

/// Orbit + Sun + planet constants: everything needed to build an epoch at estimator time t.
#[derive(Debug, Clone)]
pub struct EpochProvider {
    /// The planet.
    pub planet: Planet,
    /// The orbit.
    pub orbit: OrbitSource,
    /// The Sun model.
    pub sun: SunSource,
    /// S₀ at 1 AU (W/m²).
    pub solar_constant_w_m2: f64,
    /// Mean (1.41) or instantaneous Sun distance for S.
    pub flux_distance: FluxDistance,
    /// The albedo model the estimator's flux model uses.
    pub albedo_model: AlbedoModel,
}

impl EpochProvider {
    /// The orbit state at estimator time `t_s`.
    pub fn orbit_state(&self, t_s: f64) -> Result<OrbitState, EstimatorError> {
        if !t_s.is_finite() {
            return Err(EstimatorError::NonFiniteTime { t_s });
        }
        match &self.orbit {
            OrbitSource::Kepler {
                orbit,
                time_since_node_at_zero_s,
            } => orbit
                .state_at_time_since_node(time_since_node_at_zero_s + t_s)
                .map_err(EstimatorError::Orbit),
            #[cfg(feature = "tle")]
            OrbitSource::Tle { orbit, epoch_at_zero } => {
                let minutes = (epoch_at_zero.seconds_since(&orbit.epoch()) + t_s) / 60.0;
                orbit
                    .state_at_minutes_since_epoch(minutes)
                    .map_err(EstimatorError::Orbit)
            }
        }
    }

    /// The Sun model evaluated at estimator time `t_s`.
    pub fn sun_model(&self, t_s: f64) -> SunModel {
        match self.sun {
            SunSource::Equinox {
                days_since_vernal_equinox_at_zero,
            } => SunModel::Equinox {
                days_since_vernal_equinox: days_since_vernal_equinox_at_zero + t_s / SECONDS_PER_DAY,
            },
            SunSource::Dated { epoch_at_zero } => SunModel::Dated {
                jd_tt: epoch_at_zero.julian_date_tt() + t_s / SECONDS_PER_DAY,
            },
        }
    }

    /// The epoch geometry at estimator time `t_s`.
    pub fn geometry(&self, t_s: f64) -> Result<EpochGeometry, EstimatorError> {
        let orbit = self.orbit_state(t_s)?;
        let sun = self.sun_model(t_s).geometry(self.planet).map_err(EstimatorError::Sun)?;
        EpochGeometry::new(self.planet, &orbit, &sun, self.solar_constant_w_m2, self.flux_distance)
            .map_err(EstimatorError::Epoch)
    }

    /// The flux models' context for a geometry, in precision `T` (the full context: either albedo model).
    pub fn context<T: RealField + Copy>(&self, g: &EpochGeometry) -> Result<EpochContext<T>, EstimatorError> {
        self.context_with_capacity::<T, NODES>(g)
    }

    /// The flux models' context for a geometry, in precision `T`, with quadrature-table capacity `Q`;
    /// [`FluxError::QuadratureUnavailable`](crate::flux::FluxError::QuadratureUnavailable) when the albedo model
    /// needs a table that `Q` cannot hold ([`AlbedoModel::Quadrature`] with `Q = 0`, the
    /// [`CompactEpochContext`](crate::flux::CompactEpochContext)).
    pub fn context_with_capacity<T: RealField + Copy, const Q: usize>(
        &self,
        g: &EpochGeometry,
    ) -> Result<EpochContext<T, Q>, EstimatorError> {
        let env =
            FluxEnvironment::for_planet(&g.planet_constants, g.solar_flux_w_m2).with_albedo_model(self.albedo_model);
        EpochContext::new(&env, &g.b_matrix, &g.sun_eq, g.radius_m).map_err(EstimatorError::Flux)
    }
}
