//! NIST ITS-90 coefficients for thermocouple types K and T.
//!
//! Source: G. W. Burns, M. G. Scroger, G. F. Strouse, M. C. Croarkin and W. F. Guthrie, *Temperature-Electromotive
//! Force Reference Functions and Tables for the Letter-Designated Thermocouple Types Based on the ITS-90*, NIST
//! Monograph 175 (1993), and its electronic form NIST Standard Reference Database 60 (`srd60`):
//!
//! * reference (direct) functions E = Σ cᵢ tⁱ (+ a₀ exp(a₁ (t − a₂)²) for type K above 0 °C): Monograph 175
//!   Tables 4.3.1 (type K) and 4.7.1 (type T);
//! * inverse functions t = Σ dᵢ Eⁱ: Monograph 175 Tables 4.3.2 (type K) and 4.7.2 (type T), with their stated
//!   errors against the reference function.
//!
//! t is in °C (ITS-90), E in mV, reference junction at 0 °C. Coefficients are listed from c₀ upwards.

/// One piece of a direct reference function: valid up to `t_max_c` from the previous piece's end (the first from −270 °C).
#[derive(Debug, Clone, Copy)]
pub(crate) struct DirectRange {
    /// Upper end of the range (°C).
    pub t_max_c: f64,
    /// c₀, c₁, … (mV/°Cⁱ).
    pub c: &'static [f64],
    /// Type K's exponential term (a₀ mV, a₁ °C⁻², a₂ °C), if any.
    pub exp: Option<[f64; 3]>,
}

/// One piece of an inverse function: valid up to `e_max_mv` from the previous piece's end.
#[derive(Debug, Clone, Copy)]
pub(crate) struct InverseRange {
    /// Upper end (mV).
    pub e_max_mv: f64,
    /// d₀, d₁, … (°C/mVⁱ).
    pub d: &'static [f64],
    /// The stated error band of the inverse against the reference function (°C), [min, max].
    pub stated_error_c: [f64; 2],
}

/// Type K, −270 °C to 0 °C (Monograph 175 Table 4.3.1).
#[rustfmt::skip]
const K_DIRECT_NEG: [f64; 11] = [
    0.000000000000E+00,
    0.394501280250E-01,
    0.236223735980E-04,
   -0.328589067840E-06,
   -0.499048287770E-08,
   -0.675090591730E-10,
   -0.574103274280E-12,
   -0.310888728940E-14,
   -0.104516093650E-16,
   -0.198892668780E-19,
   -0.163226974860E-22,
];

/// Type K, 0 °C to 1372 °C (Monograph 175 Table 4.3.1), polynomial part.
#[rustfmt::skip]
const K_DIRECT_POS: [f64; 10] = [
   -0.176004136860E-01,
    0.389212049750E-01,
    0.185587700320E-04,
   -0.994575928740E-07,
    0.318409457190E-09,
   -0.560728448890E-12,
    0.560750590590E-15,
   -0.320207200030E-18,
    0.971511471520E-22,
   -0.121047212750E-25,
];

/// Type K exponential term a₀ exp(a₁ (t − a₂)²), 0 °C to 1372 °C: a₀ (mV), a₁ (°C⁻²), a₂ (°C).
const K_EXP: [f64; 3] = [0.118597600000E+00, -0.118343200000E-03, 0.126968600000E+03];

/// Type T, −270 °C to 0 °C (Monograph 175 Table 4.7.1).
#[rustfmt::skip]
const T_DIRECT_NEG: [f64; 15] = [
    0.000000000000E+00,
    0.387481063640E-01,
    0.441944343470E-04,
    0.118443231050E-06,
    0.200329735540E-07,
    0.901380195590E-09,
    0.226511565930E-10,
    0.360711542050E-12,
    0.384939398830E-14,
    0.282135219250E-16,
    0.142515947790E-18,
    0.487686622860E-21,
    0.107955392700E-23,
    0.139450270620E-26,
    0.797951539270E-30,
];

/// Type T, 0 °C to 400 °C (Monograph 175 Table 4.7.1).
#[rustfmt::skip]
const T_DIRECT_POS: [f64; 9] = [
    0.000000000000E+00,
    0.387481063640E-01,
    0.332922278800E-04,
    0.206182434040E-06,
   -0.218822568460E-08,
    0.109968809280E-10,
   -0.308157587720E-13,
    0.454791352900E-16,
   -0.275129016730E-19,
];

/// Type K inverse, −5.891 mV to 0 mV (−200 °C to 0 °C), error −0.02…0.04 °C (Table 4.3.2).
#[rustfmt::skip]
const K_INVERSE_NEG: [f64; 9] = [
    0.0000000E+00, 2.5173462E+01, -1.1662878E+00, -1.0833638E+00, -8.9773540E-01,
   -3.7342377E-01, -8.6632643E-02, -1.0450598E-02, -5.1920577E-04,
];

/// Type K inverse, 0 mV to 20.644 mV (0 °C to 500 °C), error −0.05…0.04 °C (Table 4.3.2).
#[rustfmt::skip]
const K_INVERSE_MID: [f64; 10] = [
    0.000000E+00, 2.508355E+01, 7.860106E-02, -2.503131E-01, 8.315270E-02,
   -1.228034E-02, 9.804036E-04, -4.413030E-05, 1.057734E-06, -1.052755E-08,
];

/// Type K inverse, 20.644 mV to 54.886 mV (500 °C to 1372 °C), error −0.05…0.06 °C (Table 4.3.2).
#[rustfmt::skip]
const K_INVERSE_HIGH: [f64; 7] = [
   -1.318058E+02, 4.830222E+01, -1.646031E+00, 5.464731E-02, -9.650715E-04,
    8.802193E-06, -3.110810E-08,
];

/// Type T inverse, −5.603 mV to 0 mV (−200 °C to 0 °C), error −0.02…0.04 °C (Table 4.7.2).
#[rustfmt::skip]
const T_INVERSE_NEG: [f64; 8] = [
    0.0000000E+00, 2.5949192E+01, -2.1316967E-01, 7.9018692E-01, 4.2527777E-01,
    1.3304473E-01, 2.0241446E-02, 1.2668171E-03,
];

/// Type T inverse, 0 mV to 20.872 mV (0 °C to 400 °C), error −0.03…0.03 °C (Table 4.7.2).
#[rustfmt::skip]
const T_INVERSE_POS: [f64; 7] = [
    0.000000E+00, 2.592800E+01, -7.602961E-01, 4.637791E-02, -2.165394E-03,
    6.048144E-05, -7.293422E-07,
];

/// Type K reference function.
#[rustfmt::skip]
pub(crate) const K_DIRECT: [DirectRange; 2] = [
    // −270 °C to 0 °C
    DirectRange { t_max_c: 0.0, c: &K_DIRECT_NEG, exp: None },
    DirectRange { t_max_c: 1372.0, c: &K_DIRECT_POS, exp: Some(K_EXP) },
];

/// Type T reference function.
#[rustfmt::skip]
pub(crate) const T_DIRECT: [DirectRange; 2] = [
    // −270 °C to 0 °C
    DirectRange { t_max_c: 0.0, c: &T_DIRECT_NEG, exp: None },
    DirectRange { t_max_c: 400.0, c: &T_DIRECT_POS, exp: None },
];

/// Type K inverse function. The range limits are the tabulated E at −200, 0, 500 and 1372 °C.
#[rustfmt::skip]
pub(crate) const K_INVERSE: [InverseRange; 3] = [
    // from E(−200 °C)
    InverseRange { e_max_mv: 0.0, d: &K_INVERSE_NEG, stated_error_c: [-0.02, 0.04] },
    InverseRange { e_max_mv: 20.644, d: &K_INVERSE_MID, stated_error_c: [-0.05, 0.04] },
    InverseRange { e_max_mv: 54.886, d: &K_INVERSE_HIGH, stated_error_c: [-0.05, 0.06] },
];

/// Type T inverse function. The range limits are the tabulated E at −200, 0 and 400 °C.
#[rustfmt::skip]
pub(crate) const T_INVERSE: [InverseRange; 2] = [
    // from E(−200 °C)
    InverseRange { e_max_mv: 0.0, d: &T_INVERSE_NEG, stated_error_c: [-0.02, 0.04] },
    InverseRange { e_max_mv: 20.872, d: &T_INVERSE_POS, stated_error_c: [-0.03, 0.03] },
];

/// Lower end of the inverse functions (°C): both types' inverses start at −200 °C.
pub(crate) const INVERSE_T_MIN_C: f64 = -200.0;
