//! Temperature-dependent thermophysical properties of the sensor plates (§4.2, Tables 4.10 and 4.11).
//!
//! A property is a constant, a linear formula or a table in kelvin with piecewise-linear interpolation. Outside a
//! table's range the end segment is extrapolated linearly and [`Property::in_range`] reports it, so that callers
//! can flag the estimate (space temperatures go below the 20 °C first row of Table 4.11).
//!
//! | identifier | symbol | meaning (units) |
//! |---|---|---|
//! | `density_kg_m3` | ρ | density (kg/m³) |
//! | `specific_heat` | c(T) | specific heat (J/(kg·K)) |
//! | `conductivity` | λ(T) | thermal conductivity (W/(m·K)) |
//! | `heat_capacity_scale` | 1 + δ_C | multiplicative bias on C(T) = ρ c(T), (4.2) of §3.2.1 |
//! | `conductivity_scale` | 1 + δ_λ | multiplicative bias on λ(T), (4.3) of §3.2.1 |

use nalgebra::{convert, RealField};

/// 0 °C in kelvin.
pub const ZERO_CELSIUS_K: f64 = 273.15;

/// One thermophysical property as a function of temperature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Property {
    /// The same value at every temperature.
    Constant(f64),
    /// `value = at_0c + per_k · (T − 273.15 K)`, i.e. a formula written in °C.
    LinearCelsius {
        /// Value at 0 °C.
        at_0c: f64,
        /// Slope per kelvin.
        per_k: f64,
        /// Temperature range (K) over which the formula is stated.
        range_k: [f64; 2],
    },
    /// Piecewise-linear table of `[temperature_k, value]` rows, sorted by temperature, at least two rows.
    Table(&'static [[f64; 2]]),
}

impl Property {
    /// Evaluates the property at `temp_k` (K). Tables are extrapolated linearly from their end segments.
    pub fn eval<T: RealField + Copy>(&self, temp_k: T) -> T {
        match *self {
            Property::Constant(v) => convert(v),
            Property::LinearCelsius { at_0c, per_k, .. } => {
                convert::<f64, T>(at_0c) + convert::<f64, T>(per_k) * (temp_k - convert(ZERO_CELSIUS_K))
            }
            Property::Table(rows) => table_eval(rows, temp_k),
        }
    }

    /// Whether `temp_k` lies within the temperatures the property is stated for (always true for constants).
    pub fn in_range(&self, temp_k: f64) -> bool {
        match *self {
            Property::Constant(_) => true,
            Property::LinearCelsius { range_k, .. } => temp_k >= range_k[0] && temp_k <= range_k[1],
            Property::Table(rows) => match (rows.first(), rows.last()) {
                (Some(a), Some(b)) => temp_k >= a[0] && temp_k <= b[0],
                _ => false,
            },
        }
    }
}

/// Piecewise-linear interpolation with linear extrapolation of the end segments.
fn table_eval<T: RealField + Copy>(rows: &[[f64; 2]], temp_k: T) -> T {
    let Some(first) = rows.first() else {
        return T::zero();
    };
    // Pick the segment: the first one whose upper end is ≥ T, else the last one.
    let mut seg = (*first, *first);
    for w in rows.windows(2) {
        if let [a, b] = w {
            seg = (*a, *b);
            if convert::<f64, T>(b[0]) >= temp_k {
                break;
            }
        }
    }
    let (a, b) = seg;
    let span = b[0] - a[0];
    if span <= 0.0 {
        return convert(a[1]);
    }
    let slope: T = convert((b[1] - a[1]) / span);
    convert::<f64, T>(a[1]) + slope * (temp_k - convert(a[0]))
}

/// A plate material: density, specific heat and conductivity, each cited.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Short name.
    pub name: &'static str,
    /// Density ρ (kg/m³), taken as temperature independent (the plate's mass is what matters).
    pub density_kg_m3: f64,
    /// Specific heat c(T) (J/(kg·K)).
    pub specific_heat: Property,
    /// Thermal conductivity λ(T) (W/(m·K)).
    pub conductivity: Property,
    /// Multiplicative factor on C(T) = ρ c(T) (1 for the nominal material).
    pub heat_capacity_scale: f64,
    /// Multiplicative factor on λ(T) (1 for the nominal material).
    pub conductivity_scale: f64,
}

impl Material {
    /// Volumetric heat capacity C(T) = ρ c(T) (J/(m³·K)) at `temp_k`, including the bias factor.
    pub fn heat_capacity_j_m3k<T: RealField + Copy>(&self, temp_k: T) -> T {
        convert::<f64, T>(self.density_kg_m3 * self.heat_capacity_scale) * self.specific_heat.eval(temp_k)
    }

    /// Conductivity λ(T) (W/(m·K)) at `temp_k`, including the bias factor.
    pub fn conductivity_w_mk<T: RealField + Copy>(&self, temp_k: T) -> T {
        convert::<f64, T>(self.conductivity_scale) * self.conductivity.eval(temp_k)
    }

    /// Whether both c and λ are stated (not extrapolated) at `temp_k`.
    pub fn in_range(&self, temp_k: f64) -> bool {
        self.specific_heat.in_range(temp_k) && self.conductivity.in_range(temp_k)
    }

    /// The same material with C(T) scaled by `heat_capacity_factor` and λ(T) by `conductivity_factor`, as in
    /// the §3.2.1 bias study, (4.2)–(4.3): C = C̄ (1 + δ), λ = λ̄ (1 + δ).
    pub fn biased(&self, heat_capacity_factor: f64, conductivity_factor: f64) -> Self {
        Material {
            heat_capacity_scale: self.heat_capacity_scale * heat_capacity_factor,
            conductivity_scale: self.conductivity_scale * conductivity_factor,
            ..*self
        }
    }

    /// A material with constant properties (verification against exact solutions).
    pub const fn constant(
        name: &'static str,
        density_kg_m3: f64,
        specific_heat_j_kgk: f64,
        conductivity_w_mk: f64,
    ) -> Self {
        Material {
            name,
            density_kg_m3,
            specific_heat: Property::Constant(specific_heat_j_kgk),
            conductivity: Property::Constant(conductivity_w_mk),
            heat_capacity_scale: 1.0,
            conductivity_scale: 1.0,
        }
    }
}

/// Table 4.10 (after \[24\]), copper specific heat: rows `[T (K), c (J/(kg·K))]`; the table gives kJ/(kg·K).
pub const COPPER_SPECIFIC_HEAT_TABLE_4_10: [[f64; 2]; 7] = [
    [83.0, 259.0],
    [293.0, 381.0],
    [373.0, 399.0],
    [573.0, 422.0],
    [873.0, 456.0],
    [1173.0, 482.0],
    [1356.0, 533.0],
];

/// Table 4.10 (after \[24\]), copper conductivity: rows `[T (K), λ (W/(m·K))]`.
pub const COPPER_CONDUCTIVITY_TABLE_4_10: [[f64; 2]; 6] = [
    [83.0, 480.0],
    [293.0, 395.0],
    [373.0, 392.0],
    [573.0, 373.0],
    [873.0, 344.0],
    [1173.0, 321.0],
];

/// Copper with c(T) and λ(T) from Table 4.10 and ρ = 8930 kg/m³ (Table 4.10 at 293 K).
pub const COPPER_TABLE_4_10: Material = Material {
    name: "copper (Table 4.10)",
    density_kg_m3: 8930.0,
    specific_heat: Property::Table(&COPPER_SPECIFIC_HEAT_TABLE_4_10),
    conductivity: Property::Table(&COPPER_CONDUCTIVITY_TABLE_4_10),
    heat_capacity_scale: 1.0,
    conductivity_scale: 1.0,
};

/// The ДРТП-1 copper of §4.4, (4.2): ρ = 8930 kg/m³ (at 20 °C), c = 389 + 0.042·T J/(kg·K) with T in °C;
/// λ(T) from Table 4.10. The formula is stated for the test range; we take it over −150…+150 °C, the ЭКОМ-2
/// range (Table 4.9, item 11). At 20 °C it gives 389.8 J/(kg·K), 2.3 % above Table 4.10's 381.
pub const COPPER_DRTP1: Material = Material {
    name: "copper (DRTP-1, eq. 4.2)",
    density_kg_m3: 8930.0,
    specific_heat: Property::LinearCelsius {
        at_0c: 389.0,
        per_k: 0.042,
        range_k: [ZERO_CELSIUS_K - 150.0, ZERO_CELSIUS_K + 150.0],
    },
    conductivity: Property::Table(&COPPER_CONDUCTIVITY_TABLE_4_10),
    heat_capacity_scale: 1.0,
    conductivity_scale: 1.0,
};

/// Table 4.11 (material passport \[56\]), OTM-931 conductivity: rows `[T (K), λ (W/(m·K))]` at 20, 100, 500, 800,
/// 1100 °C (stated ±10 %).
pub const OTM931_CONDUCTIVITY_TABLE_4_11: [[f64; 2]; 5] = [
    [ZERO_CELSIUS_K + 20.0, 20.9],
    [ZERO_CELSIUS_K + 100.0, 18.9],
    [ZERO_CELSIUS_K + 500.0, 13.6],
    [ZERO_CELSIUS_K + 800.0, 11.0],
    [ZERO_CELSIUS_K + 1100.0, 9.0],
];

/// Table 4.11 (material passport \[56\]), OTM-931 specific heat: rows `[T (K), c (J/(kg·K))]`; the table gives
/// J/(g·K) (stated ±10 %).
pub const OTM931_SPECIFIC_HEAT_TABLE_4_11: [[f64; 2]; 5] = [
    [ZERO_CELSIUS_K + 20.0, 690.0],
    [ZERO_CELSIUS_K + 100.0, 810.0],
    [ZERO_CELSIUS_K + 500.0, 1160.0],
    [ZERO_CELSIUS_K + 800.0, 1240.0],
    [ZERO_CELSIUS_K + 1100.0, 1250.0],
];

/// OTM-931 reaction-bonded silicon nitride (§4.2.3, Table 4.11).
///
/// The passport gives an apparent density of 2600–2750 kg/m³. We take ρ = 2680 kg/m³: it is the value that makes
/// Table 4.11's own diffusivity column a = λ/(ρc) consistent (a·10⁶ = 11.2, 8.7, 4.4, 3.3, 2.7 m²/s imply ρ = 2704,
/// 2682, 2665, 2688, 2667 kg/m³; mean 2681).
pub const OTM931: Material = Material {
    name: "OTM-931 (Table 4.11)",
    density_kg_m3: 2680.0,
    specific_heat: Property::Table(&OTM931_SPECIFIC_HEAT_TABLE_4_11),
    conductivity: Property::Table(&OTM931_CONDUCTIVITY_TABLE_4_11),
    heat_capacity_scale: 1.0,
    conductivity_scale: 1.0,
};

/// Aluminium alloy 6061-T6 (the dissertation's §4.2.1 mentions aluminium-alloy sensing elements without data):
/// ρ = 2700 kg/m³, c = 896 J/(kg·K), λ = 167 W/(m·K) at room temperature (ASM Aerospace Specification Metals
/// data sheet for 6061-T6; MatWeb). Constant properties: over −150…+150 °C c varies about ±15 %, so treat
/// this preset as indicative.
pub const ALUMINIUM_6061_T6: Material = Material::constant("aluminium 6061-T6", 2700.0, 896.0, 167.0);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_hit_their_rows() {
        // Interpolation must reproduce every printed row exactly (up to f64 rounding of the K offset).
        for row in OTM931_SPECIFIC_HEAT_TABLE_4_11 {
            assert!((OTM931.specific_heat.eval(row[0]) - row[1]).abs() < 1e-9);
        }
        for row in COPPER_CONDUCTIVITY_TABLE_4_10 {
            assert!((COPPER_TABLE_4_10.conductivity.eval(row[0]) - row[1]).abs() < 1e-9);
        }
        // Midpoint of 20–100 °C: (690 + 810)/2.
        assert!((OTM931.specific_heat.eval(ZERO_CELSIUS_K + 60.0) - 750.0).abs() < 1e-9);
    }

    #[test]
    fn extrapolation_is_linear_and_flagged() {
        // −20 °C: the 20–100 °C slope 1.5 J/(kg·K²) extended 40 K below 20 °C → 690 − 60 = 630.
        let t = ZERO_CELSIUS_K - 20.0;
        assert!((OTM931.specific_heat.eval(t) - 630.0).abs() < 1e-9);
        assert!(!OTM931.in_range(t));
        assert!(OTM931.in_range(ZERO_CELSIUS_K + 50.0));
    }

    #[test]
    fn drtp1_formula_and_bias() {
        // (4.2) at 20 °C: 389 + 0.042·20 = 389.84 J/(kg·K).
        let c: f64 = COPPER_DRTP1.specific_heat.eval(ZERO_CELSIUS_K + 20.0);
        assert!((c - 389.84).abs() < 1e-9);
        let b = OTM931.biased(1.1, 1.0);
        let ratio: f64 = b.heat_capacity_j_m3k(300.0) / OTM931.heat_capacity_j_m3k(300.0);
        assert!((ratio - 1.1).abs() < 1e-12);
        // f32 agrees with f64 to f32 rounding (relative 1e-6).
        let c32: f32 = OTM931.heat_capacity_j_m3k(300.0f32);
        let c64: f64 = OTM931.heat_capacity_j_m3k(300.0);
        assert!(((c32 as f64) - c64).abs() / c64 < 1e-6);
    }
}
