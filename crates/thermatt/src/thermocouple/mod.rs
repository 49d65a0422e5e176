//! Thermocouple conversions: the NIST ITS-90 reference functions of types K and T, both directions, with
//! cold-junction compensation.
//!
//! The dissertation's ДРТП-1 plate carries a type K (chromel–alumel) thermocouple (SPEC §6); the commercial
//! reference sensor uses type T (copper–constantan). Coefficients and ranges are NIST Monograph 175 / SRD 60's
//! (`thermocouple/nist.rs` cites the tables).
//!
//! | quantity | symbol | unit |
//! |---|---|---|
//! | hot-junction temperature | t | °C (ITS-90) |
//! | EMF against a 0 °C reference junction | E(t) | mV |
//! | Seebeck coefficient | S = dE/dt | mV/°C |
//! | cold-junction temperature | t_cj | °C |
//!
//! **Direct.** E(t) = Σ cᵢ tⁱ, plus a₀ exp(a₁ (t − a₂)²) for type K above 0 °C, over −270…1372 °C (K) and
//! −270…400 °C (T).
//!
//! **Inverse.** NIST's inverse polynomials t ≈ Σ dᵢ Eⁱ carry a stated error of up to ±0.06 °C (K) and ±0.04 °C
//! (T). [`ThermocoupleType::temperature_c`] starts from them and takes [`NEWTON_STEPS`] Newton steps on the
//! direct function, t ← t − (E(t) − E)/S(t). Newton converges quadratically: with |t₀ − t| ≤ 0.06 °C and
//! |S′/2S| ≤ 0.02 °C⁻¹ the first step leaves ≲ 10⁻⁴ °C and the second ≲ 10⁻¹⁰ °C. Measured against the
//! committed NIST fixture (`fixtures/thermocouple/`): the worst error after two steps is below 10⁻⁹ °C for both
//! types (the fixture test asserts 0.01 °C as the contract and 10⁻⁶ °C as the achieved bound). The inverse is
//! defined where NIST defines its inverse polynomials, from −200 °C to the top of the range; E outside
//! [E(−200 °C), E(t_max)] is a range error.
//!
//! **Cold-junction compensation.** A voltmeter whose terminals sit at t_cj reads E_meas = E(t) − E(t_cj), so
//! E_total = E_meas + E(t_cj) and t = E⁻¹(E_total) ([`ThermocoupleType::compensated_temperature_c`]). The inverse
//! range is chosen from E_total, never from E_meas.
//!
//! **Precision.** The conversions are f64 only, with f32 wrappers (`*_f32`) for the firmware. The direct
//! polynomials reach t⁹…t¹⁴ with coefficients down to 10⁻³⁰ and partial sums that cancel (type K at −270 °C:
//! terms of ≈ 100 mV summing to −6.5 mV), and the Newton residual E(t) − E must resolve ≈ 4·10⁻⁴ mV for 0.01 °C
//! at 54 mV; f64 keeps one source with a single, tested accuracy. The cost is small where it matters: a
//! conversion runs once per sample and channel (≈ 1 Hz × 6 on the target), and `docs/PERFORMANCE.firmware.md`
//! gives its measured instruction count on the Cortex-M4F, whose FPU is single precision only.
//!
//! Every failure is a [`ThermocoupleError`] carrying the offending value; NaN input is a range error too.

use core::fmt;

mod nist;

use nist::{DirectRange, InverseRange};

/// Newton steps taken after the inverse polynomial by [`ThermocoupleType::temperature_c`].
pub const NEWTON_STEPS: u32 = 2;

/// A letter-designated thermocouple type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ThermocoupleType {
    /// Type K, chromel (Ni-Cr) versus alumel (Ni-Al): −270 °C to 1372 °C.
    K,
    /// Type T, copper versus constantan (Cu-Ni): −270 °C to 400 °C.
    T,
}

/// Errors of the thermocouple conversions. Each carries the offending value and the valid range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThermocoupleError {
    /// A hot-junction temperature outside the reference function's range (or NaN).
    TemperatureOutOfRange {
        /// The thermocouple type.
        thermocouple: ThermocoupleType,
        /// The temperature given (°C).
        temperature_c: f64,
        /// Lower end of the range (°C).
        min_c: f64,
        /// Upper end of the range (°C).
        max_c: f64,
    },
    /// An EMF outside the inverse function's domain (or NaN). For a compensated conversion this is E_total.
    EmfOutOfRange {
        /// The thermocouple type.
        thermocouple: ThermocoupleType,
        /// The EMF against a 0 °C reference (mV).
        emf_mv: f64,
        /// Lower end of the domain (mV), E(−200 °C).
        min_mv: f64,
        /// Upper end of the domain (mV), E(t_max).
        max_mv: f64,
    },
    /// A cold-junction temperature outside the reference function's range (or NaN).
    ColdJunctionOutOfRange {
        /// The thermocouple type.
        thermocouple: ThermocoupleType,
        /// The cold-junction temperature given (°C).
        cold_junction_c: f64,
        /// Lower end of the range (°C).
        min_c: f64,
        /// Upper end of the range (°C).
        max_c: f64,
    },
}

impl fmt::Display for ThermocoupleType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ThermocoupleType::K => "K",
            ThermocoupleType::T => "T",
        })
    }
}

impl fmt::Display for ThermocoupleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ThermocoupleError::TemperatureOutOfRange {
                thermocouple,
                temperature_c,
                min_c,
                max_c,
            } => write!(
                f,
                "type {thermocouple}: temperature {temperature_c} °C outside {min_c}…{max_c} °C"
            ),
            ThermocoupleError::EmfOutOfRange {
                thermocouple,
                emf_mv,
                min_mv,
                max_mv,
            } => write!(f, "type {thermocouple}: EMF {emf_mv} mV outside {min_mv}…{max_mv} mV"),
            ThermocoupleError::ColdJunctionOutOfRange {
                thermocouple,
                cold_junction_c,
                min_c,
                max_c,
            } => write!(
                f,
                "type {thermocouple}: cold-junction temperature {cold_junction_c} °C outside {min_c}…{max_c} °C"
            ),
        }
    }
}

/// Horner's rule, Σ cᵢ xⁱ with `c` from c₀ upwards.
fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// d/dx Σ cᵢ xⁱ = Σ i cᵢ xⁱ⁻¹.
fn horner_derivative(c: &[f64], x: f64) -> f64 {
    c.iter()
        .enumerate()
        .skip(1)
        .rev()
        .fold(0.0, |acc, (i, &ci)| acc * x + (i as f64) * ci)
}

impl ThermocoupleType {
    fn direct(self) -> &'static [DirectRange] {
        match self {
            ThermocoupleType::K => &nist::K_DIRECT,
            ThermocoupleType::T => &nist::T_DIRECT,
        }
    }

    fn inverse(self) -> &'static [InverseRange] {
        match self {
            ThermocoupleType::K => &nist::K_INVERSE,
            ThermocoupleType::T => &nist::T_INVERSE,
        }
    }

    /// The range of the reference function (°C): [−270, 1372] for K, [−270, 400] for T.
    pub fn temperature_range_c(self) -> [f64; 2] {
        match self {
            ThermocoupleType::K => [-270.0, 1372.0],
            ThermocoupleType::T => [-270.0, 400.0],
        }
    }

    /// The range of hot-junction temperatures the inverse returns (°C): from −200 °C, where NIST's inverse
    /// polynomials start, to the top of the reference range.
    pub fn inverse_temperature_range_c(self) -> [f64; 2] {
        let [_, hi] = self.temperature_range_c();
        [nist::INVERSE_T_MIN_C, hi]
    }

    /// The domain of the inverse (mV): [E(−200 °C), E(t_max)].
    pub fn emf_range_mv(self) -> [f64; 2] {
        let [lo, hi] = self.inverse_temperature_range_c();
        [self.eval(lo).0, self.eval(hi).0]
    }

    /// The piece of the reference function for `t_c` (assumed in range; the last piece beyond).
    fn piece(self, t_c: f64) -> Option<&'static DirectRange> {
        let pieces = self.direct();
        pieces.iter().find(|p| t_c <= p.t_max_c).or(pieces.last())
    }

    /// (E, dE/dt) at `t_c`, without a range check.
    fn eval(self, t_c: f64) -> (f64, f64) {
        let Some(p) = self.piece(t_c) else {
            return (f64::NAN, f64::NAN);
        };
        let mut e = horner(p.c, t_c);
        let mut s = horner_derivative(p.c, t_c);
        if let Some([a0, a1, a2]) = p.exp {
            // a₀ exp(a₁ (t − a₂)²) and its derivative 2 a₁ (t − a₂) · a₀ exp(…)
            let dt = t_c - a2;
            let g = a0 * libm::exp(a1 * dt * dt);
            e += g;
            s += 2.0 * a1 * dt * g;
        }
        (e, s)
    }

    fn check_temperature(self, temperature_c: f64) -> Result<(), ThermocoupleError> {
        let [min_c, max_c] = self.temperature_range_c();
        if !(temperature_c >= min_c && temperature_c <= max_c) {
            return Err(ThermocoupleError::TemperatureOutOfRange {
                thermocouple: self,
                temperature_c,
                min_c,
                max_c,
            });
        }
        Ok(())
    }

    /// The reference function E(t) (mV, reference junction at 0 °C) at `temperature_c` (°C).
    pub fn emf_mv(self, temperature_c: f64) -> Result<f64, ThermocoupleError> {
        self.check_temperature(temperature_c)?;
        Ok(self.eval(temperature_c).0)
    }

    /// The Seebeck coefficient S = dE/dt (mV/°C) at `temperature_c` (°C).
    pub fn seebeck_mv_per_c(self, temperature_c: f64) -> Result<f64, ThermocoupleError> {
        self.check_temperature(temperature_c)?;
        Ok(self.eval(temperature_c).1)
    }

    fn check_emf(self, emf_mv: f64) -> Result<(), ThermocoupleError> {
        let [min_mv, max_mv] = self.emf_range_mv();
        if !(emf_mv >= min_mv && emf_mv <= max_mv) {
            return Err(ThermocoupleError::EmfOutOfRange {
                thermocouple: self,
                emf_mv,
                min_mv,
                max_mv,
            });
        }
        Ok(())
    }

    /// NIST's stated error band [min, max] (°C) of the inverse polynomial piece that serves `emf_mv`, or `None`
    /// outside the inverse domain.
    pub fn inverse_polynomial_error_band_c(self, emf_mv: f64) -> Option<[f64; 2]> {
        self.check_emf(emf_mv).ok()?;
        let pieces = self.inverse();
        pieces
            .iter()
            .find(|p| emf_mv <= p.e_max_mv)
            .or(pieces.last())
            .map(|p| p.stated_error_c)
    }

    /// NIST's inverse polynomial alone (°C) for `emf_mv` (mV, 0 °C reference), error up to ±0.06 °C.
    ///
    /// The piece is chosen from `emf_mv`; at the very top of the domain (E(t_max) lies a few µV above the
    /// tabulated end of the last piece) the last piece is used.
    pub fn inverse_polynomial_c(self, emf_mv: f64) -> Result<f64, ThermocoupleError> {
        self.check_emf(emf_mv)?;
        Ok(self.inverse_unchecked(emf_mv))
    }

    fn inverse_unchecked(self, emf_mv: f64) -> f64 {
        let pieces = self.inverse();
        match pieces.iter().find(|p| emf_mv <= p.e_max_mv).or(pieces.last()) {
            Some(p) => horner(p.d, emf_mv),
            None => f64::NAN,
        }
    }

    /// The hot-junction temperature (°C) for `emf_mv` (mV, reference junction at 0 °C): the inverse polynomial
    /// followed by [`NEWTON_STEPS`] Newton steps on the reference function.
    pub fn temperature_c(self, emf_mv: f64) -> Result<f64, ThermocoupleError> {
        self.temperature_c_with_steps(emf_mv, NEWTON_STEPS)
    }

    /// As [`ThermocoupleType::temperature_c`] with a chosen number of Newton steps (0 gives the inverse
    /// polynomial). Iterates stay within [`ThermocoupleType::inverse_temperature_range_c`].
    pub fn temperature_c_with_steps(self, emf_mv: f64, newton_steps: u32) -> Result<f64, ThermocoupleError> {
        self.check_emf(emf_mv)?;
        let [lo, hi] = self.inverse_temperature_range_c();
        let mut t = self.inverse_unchecked(emf_mv).clamp(lo, hi);
        for _ in 0..newton_steps {
            let (e, s) = self.eval(t);
            // S ≥ 0.015 mV/°C over −200…t_max for both types, so the step is always defined.
            t = (t - (e - emf_mv) / s).clamp(lo, hi);
        }
        Ok(t)
    }

    /// Cold-junction compensation: the hot-junction temperature (°C) from the EMF a voltmeter reads across
    /// terminals at `cold_junction_c` (°C), `measured_emf_mv` = E(t) − E(t_cj) (mV).
    ///
    /// E_total = E_meas + E(t_cj), then t = E⁻¹(E_total); the inverse range follows from E_total. Errors: the
    /// cold junction outside the reference range, or E_total outside the inverse domain (the error carries
    /// E_total).
    pub fn compensated_temperature_c(
        self,
        measured_emf_mv: f64,
        cold_junction_c: f64,
    ) -> Result<f64, ThermocoupleError> {
        let [min_c, max_c] = self.temperature_range_c();
        if !(cold_junction_c >= min_c && cold_junction_c <= max_c) {
            return Err(ThermocoupleError::ColdJunctionOutOfRange {
                thermocouple: self,
                cold_junction_c,
                min_c,
                max_c,
            });
        }
        let e_total = measured_emf_mv + self.eval(cold_junction_c).0;
        self.temperature_c(e_total)
    }

    /// f32 form of [`ThermocoupleType::emf_mv`] (computed in f64, rounded once).
    pub fn emf_mv_f32(self, temperature_c: f32) -> Result<f32, ThermocoupleError> {
        self.emf_mv(f64::from(temperature_c)).map(|e| e as f32)
    }

    /// f32 form of [`ThermocoupleType::temperature_c`] (computed in f64, rounded once).
    pub fn temperature_c_f32(self, emf_mv: f32) -> Result<f32, ThermocoupleError> {
        self.temperature_c(f64::from(emf_mv)).map(|t| t as f32)
    }

    /// f32 form of [`ThermocoupleType::compensated_temperature_c`] (computed in f64, rounded once).
    pub fn compensated_temperature_c_f32(
        self,
        measured_emf_mv: f32,
        cold_junction_c: f32,
    ) -> Result<f32, ThermocoupleError> {
        self.compensated_temperature_c(f64::from(measured_emf_mv), f64::from(cold_junction_c))
            .map(|t| t as f32)
    }
}

#[cfg(test)]
mod tests;
