//! Random test geometries for studies and property tests: a random LEO orbit position, a random date in the
//! dissertation's Sun model, and a random attitude, all from a seeded generator.

use rand_xoshiro::rand_core::RngCore;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::epoch::EpochGeometry;
use thermatt::flux::{AlbedoModel, EpochContext, FluxEnvironment};
use thermatt::frames::Attitude;
use thermatt::nalgebra::RealField;
use thermatt::orbit::{KeplerOrbit, OrbitElements};
use thermatt::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use thermatt::sun::{FluxDistance, SunModel};

/// A uniform draw in [0, 1).
pub fn uniform(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// One random geometry.
#[derive(Debug, Clone, Copy)]
pub struct RandomGeometry {
    /// The epoch geometry.
    pub geometry: EpochGeometry,
    /// The true attitude.
    pub truth: Attitude<f64>,
    /// Perigee and apogee altitudes (km), RAAN, inclination, argument of perigee, argument of latitude (deg).
    pub elements_km_deg: [f64; 6],
    /// Days since the vernal equinox.
    pub days: f64,
}

impl RandomGeometry {
    /// The flux context in precision `T`.
    pub fn context<T: RealField + Copy>(&self, model: AlbedoModel) -> Option<EpochContext<T>> {
        let g = &self.geometry;
        let env = FluxEnvironment::for_planet(&g.planet_constants, g.solar_flux_w_m2).with_albedo_model(model);
        EpochContext::new(&env, &g.b_matrix, &g.sun_eq, g.radius_m).ok()
    }
}

/// Draws a geometry: perigee altitude 300–1500 km, apogee up to 300 km higher (capped at 1500 km), all RAAN,
/// inclinations 0–180°, all arguments of perigee and latitude, any day of the year, and a uniformly random
/// rotation (a random unit quaternion) as the attitude. With `lit_only`, geometries in shadow are redrawn.
pub fn draw(rng: &mut Xoshiro256PlusPlus, lit_only: bool) -> RandomGeometry {
    loop {
        let hp = 300.0 + 1200.0 * uniform(rng);
        let ha = (hp + 300.0 * uniform(rng)).min(1500.0);
        let raan = 360.0 * uniform(rng);
        let inc = (1.0 - 2.0 * uniform(rng)).acos().to_degrees();
        let argp = 360.0 * uniform(rng);
        let u = 360.0 * uniform(rng);
        let days = 365.25 * uniform(rng);
        // Uniform rotation (Shoemake): q = (√(1−a) sin 2πb, √(1−a) cos 2πb, √a sin 2πc, √a cos 2πc).
        let (a, b, c) = (uniform(rng), uniform(rng), uniform(rng));
        let tau = std::f64::consts::TAU;
        let q = [
            (1.0 - a).sqrt() * (tau * b).sin(),
            (1.0 - a).sqrt() * (tau * b).cos(),
            a.sqrt() * (tau * c).sin(),
            a.sqrt() * (tau * c).cos(),
        ];
        let Ok(truth) = Attitude::from_quaternion(q) else {
            continue;
        };
        let Ok(orbit) = KeplerOrbit::new(
            OrbitElements::from_km_deg(hp, ha, raan, inc, argp),
            &Planet::Earth.constants(),
        ) else {
            continue;
        };
        let Ok(state) = orbit.state_at_arg_latitude(u.to_radians()) else {
            continue;
        };
        let Ok(sun) = (SunModel::Equinox {
            days_since_vernal_equinox: days,
        })
        .geometry(Planet::Earth) else {
            continue;
        };
        let Ok(geometry) = EpochGeometry::new(
            Planet::Earth,
            &state,
            &sun,
            SOLAR_CONSTANT_DISSERTATION_W_M2,
            FluxDistance::Mean,
        ) else {
            continue;
        };
        if lit_only && geometry.in_shadow {
            continue;
        }
        return RandomGeometry {
            geometry,
            truth,
            elements_km_deg: [hp, ha, raan, inc, argp, u],
            days,
        };
    }
}
