//! The planet's own infrared emission q_e for the three planet types (1.80–1.82).
//!
//! All three are written as q_e = c₁ φ₁ + c₂ φ₂ with per-epoch coefficients:
//!
//! | type | planets | c₁ | c₂ |
//! |---|---|---|---|
//! | 1 (1.80) | Earth, Venus | (1 − A_α) S / 4 | 0 |
//! | 2 (1.81) | Moon, Mercury | 0 | (1 − A_α) S |
//! | 3 (1.82) | Mars | C₁ | C₂ |
//!
//! (1.81) cites (1.73) for φ₂, but φ₂ is (1.68) (SPEC §8 erratum); we use φ₂ of the selected albedo model.
//!
//! ## Mars constants C₁, C₂ (1.82)
//!
//! The dissertation gives no values. (1.82) says that the exitance is the night-side constant C₁ everywhere plus a
//! part that follows the solar zenith distance Ψ₀: M(Ψ₀) = C₁ + C₂ cos⁺Ψ₀ (this is what C₁φ₁ + C₂φ₂ integrates).
//! We take
//!
//! * the night side at T_night = 160 K: MGS TES measured 2 AM surface temperatures of −120 °C to −65 °C
//!   (153–208 K; NASA/JPL Photojournal PIA02016, 1999); 160 K is near the cold end, where most of the night side
//!   sits before dawn (Viking IRTM, Kieffer et al. 1977, JGR 82, 4249). C₁ = σ T_night⁴ = 37.2 W/m²;
//! * the sub-solar point at T_ss = 290 K: Viking IRTM's warmest soils reach about +27 °C (300 K; Kieffer et al.
//!   1977, as summarised by Tillman, "Mars temperature overview", Univ. of Washington), typical low-latitude
//!   noon values are ≈ 290 K. The sub-solar exitance σ T_ss⁴ = 401.1 W/m² = C₁ + C₂, so C₂ = 363.9 W/m².
//!
//! Check: the planet-mean exitance is C₁ + C₂/4 = 128 W/m² (the mean of cos⁺Ψ₀ over the sphere is 1/4), against
//! the absorbed mean (1 − 0.2)·(1398/1.52²)/4 = 121 W/m²: within 6 %, so the pair is energetically sensible.

/// Stefan–Boltzmann constant σ (W m⁻² K⁻⁴), CODATA 2018 (exact in the 2019 SI).
pub const STEFAN_BOLTZMANN_W_M2_K4: f64 = 5.670_374_419e-8;

/// Mars night-side surface radiative temperature T_night (K) behind C₁ (see the module docs).
pub const MARS_NIGHT_TEMPERATURE_K: f64 = 160.0;

/// Mars sub-solar surface radiative temperature T_ss (K) behind C₁ + C₂ (see the module docs).
pub const MARS_SUBSOLAR_TEMPERATURE_K: f64 = 290.0;

/// C₁ (1.82) for Mars: σ T_night⁴ (W/m²).
pub fn mars_c1_w_m2() -> f64 {
    let t2 = MARS_NIGHT_TEMPERATURE_K * MARS_NIGHT_TEMPERATURE_K;
    STEFAN_BOLTZMANN_W_M2_K4 * t2 * t2
}

/// C₂ (1.82) for Mars: σ T_ss⁴ − C₁ (W/m²), so that the sub-solar exitance is σ T_ss⁴.
pub fn mars_c2_w_m2() -> f64 {
    let t2 = MARS_SUBSOLAR_TEMPERATURE_K * MARS_SUBSOLAR_TEMPERATURE_K;
    STEFAN_BOLTZMANN_W_M2_K4 * t2 * t2 - mars_c1_w_m2()
}

/// The planet-IR model with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlanetIr {
    /// Type 1 (1.80): q_e = (1 − A_α)/4 · S · φ₁.
    Uniform,
    /// Type 2 (1.81): q_e = (1 − A_α) · S · φ₂.
    Insolation,
    /// Type 3 (1.82): q_e = C₁ φ₁ + C₂ φ₂.
    Mixed {
        /// C₁, the night-side exitance (W/m²).
        night_w_m2: f64,
        /// C₂, the exitance added at zero solar zenith distance (W/m²).
        day_w_m2: f64,
    },
}

impl PlanetIr {
    /// Type 3 with the Mars constants of this module.
    pub fn mars() -> Self {
        PlanetIr::Mixed {
            night_w_m2: mars_c1_w_m2(),
            day_w_m2: mars_c2_w_m2(),
        }
    }

    /// The coefficients (c₁, c₂) of q_e = c₁ φ₁ + c₂ φ₂ for albedo A_α and solar flux S (W/m²).
    pub fn coefficients(self, albedo: f64, solar_flux_w_m2: f64) -> (f64, f64) {
        match self {
            PlanetIr::Uniform => ((1.0 - albedo) * 0.25 * solar_flux_w_m2, 0.0),
            PlanetIr::Insolation => (0.0, (1.0 - albedo) * solar_flux_w_m2),
            PlanetIr::Mixed { night_w_m2, day_w_m2 } => (night_w_m2, day_w_m2),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mars_constants_balance_absorbed_sunlight() {
        let c1 = mars_c1_w_m2();
        let c2 = mars_c2_w_m2();
        assert!((c1 - 37.16).abs() < 0.01, "{c1}");
        assert!((c1 + c2 - 401.1).abs() < 0.1, "{}", c1 + c2);
        // Global mean emission vs absorbed solar at Mars (A = 0.2, S₀ = 1398, L = 1.52): within 10 %.
        let absorbed = (1.0 - 0.2) * 1398.0 / (1.52 * 1.52) / 4.0;
        let emitted = c1 + c2 / 4.0;
        assert!((emitted / absorbed - 1.0).abs() < 0.10, "{emitted} vs {absorbed}");
    }
}
