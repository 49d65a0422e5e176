//! The physical flux model as the solver sees it: an epoch context and the sensor plates.

use super::init::InitGeometry;
use super::problem::{FluxModel, Observability};
use super::AttitudeError;
use crate::flux::{self, EpochContext, Plate};
use crate::frames::Attitude;
use nalgebra::{RealField, Vector3};

/// Below this sin²θ₀ the planet terms are called negligible: both albedo and IR scale as sin²θ₀ · S, so at 1% the
/// planet adds at most about 1% of S to any plate (sin θ₀ = 0.1, about ten planet radii; GEO is 2.3%).
pub const PLANET_NEGLIGIBLE_SIN2_THETA0: f64 = 0.01;

/// The six-plate (or any) sensor set at one epoch, implementing [`FluxModel`] through [`flux::absorbed_with_jacobian`].
#[derive(Debug, Clone, Copy)]
pub struct PlateModel<'a, T, const Q: usize = { crate::flux::quadrature::NODES }> {
    ctx: &'a EpochContext<T, Q>,
    plates: &'a [Plate<T>],
}

impl<'a, T: RealField + Copy, const Q: usize> PlateModel<'a, T, Q> {
    /// Joins an epoch context and the plates.
    pub fn new(ctx: &'a EpochContext<T, Q>, plates: &'a [Plate<T>]) -> Self {
        PlateModel { ctx, plates }
    }

    /// The epoch context.
    pub fn context(&self) -> &'a EpochContext<T, Q> {
        self.ctx
    }

    /// The plates.
    pub fn plates(&self) -> &'a [Plate<T>] {
        self.plates
    }
}

impl<T: RealField + Copy, const Q: usize> FluxModel<T> for PlateModel<'_, T, Q> {
    fn sensor_count(&self) -> usize {
        self.plates.len()
    }

    fn evaluate(&self, attitude: &Attitude<T>, flux: &mut [T], jacobian: &mut [[T; 3]]) -> Result<(), AttitudeError> {
        flux::absorbed_with_jacobian(self.ctx, self.plates, attitude, flux, jacobian).map_err(AttitudeError::Flux)
    }

    fn normal(&self, sensor: usize) -> Option<Vector3<T>> {
        self.plates.get(sensor).map(Plate::normal_body)
    }

    /// The odd-part vector of [`flux::odd::odd_vector`] for the plates' mean coating (exact when every plate has
    /// the same coating, as on the dissertation's CubeSat), the Sun and the shadow flag.
    fn init_geometry(&self) -> Option<InitGeometry<T>> {
        let count = self.plates.len();
        if count == 0 {
            return None;
        }
        let n: T = nalgebra::convert(count as f64);
        let a_s = self.plates.iter().fold(T::zero(), |a, p| a + p.absorptivity()) / n;
        let eps = self.plates.iter().fold(T::zero(), |a, p| a + p.emissivity()) / n;
        Some(InitGeometry {
            odd_orbital: flux::odd::odd_vector(self.ctx, a_s, eps),
            sun_orbital: self.ctx.sun_orbital(),
            in_shadow: self.ctx.in_shadow(),
        })
    }

    fn observability(&self) -> Observability {
        let info = self.ctx.info();
        let s = libm::sin(info.theta0_rad);
        Observability {
            yaw_observable: !info.in_shadow,
            planet_negligible: s * s < PLANET_NEGLIGIBLE_SIN2_THETA0,
        }
    }
}
