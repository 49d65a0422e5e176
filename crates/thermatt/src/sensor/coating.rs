//! Thermo-optical coatings of the sensing face: solar absorptance A_S and hemispherical emittance ε (§4.2).

/// A coating's thermo-optical properties.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coating {
    /// Short name.
    pub name: &'static str,
    /// Solar absorptance A_S (–).
    pub solar_absorptance: f64,
    /// Hemispherical infrared emittance ε (–); the face radiates ε σ T⁴.
    pub emissivity: f64,
    /// Temperature range (K) over which the coating is rated.
    pub range_k: [f64; 2],
}

/// ЭКОМ-2 black enamel, Table 4.9 (specification TU 2313-394-56897835-2005 \[64\], measured column): A_S = 0.96,
/// ε = 0.92, rated −150…+150 °C (item 11). The value used in every simulation of the dissertation.
pub const EKOM2: Coating = Coating {
    name: "EKOM-2 black enamel",
    solar_absorptance: 0.96,
    emissivity: 0.92,
    range_k: [123.15, 423.15],
};

/// Black nickel, §4.2.1 (solar sensor of Fig. 4.6): A_S = 0.9, ε = 0.3. No rated range is given; we take the
/// ЭКОМ-2 range.
pub const BLACK_NICKEL: Coating = Coating {
    name: "black nickel",
    solar_absorptance: 0.9,
    emissivity: 0.3,
    range_k: [123.15, 423.15],
};

/// АК-573 enamel, §4.2.1 (planet sensor of Fig. 4.6): A_S = 0.2, ε = 0.8. No rated range is given; we take the
/// ЭКОМ-2 range.
pub const AK573: Coating = Coating {
    name: "AK-573 enamel",
    solar_absorptance: 0.2,
    emissivity: 0.8,
    range_k: [123.15, 423.15],
};
