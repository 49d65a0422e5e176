//! The isothermal (thin) plate, (1.2)–(1.3), with the optional back-face leak:
//!
//! ```text
//! d ρ c(T) dT/dτ = q_abs,ext(τ) − ε σ T⁴ − h (T − T_s),     T(0) = T₀,     h = G / A
//! ```
//!
//! ## Integrator
//!
//! Classical fourth-order Runge–Kutta with a fixed sub-step inside each call. The problem is not stiff: its
//! only time constant is τ_th = d ρ c / (4 ε σ T³ + h) — about 180 s for ДРТП-1 at 300 K and ≈ 1000 s for
//! ДРТП-2 — while the inputs change over tens of seconds. Each call therefore splits its interval into
//! sub-steps h_sub ≤ τ_th/20, which keeps RK4 far inside its stability limit (h λ ≤ 2.78) and its local error
//! (h λ)⁵/120 below 3·10⁻⁹ of the transient. A fixed rule is predictable on an MCU; an adaptive step would buy
//! nothing for so smooth a system. The flux is linear in time within a call.
//!
//! The emitted energy ∫ ε σ T⁴ dτ is integrated with the same RK4 stages, so that an energy balance can be
//! checked exactly.

use super::preset::SensorSpec;
use super::{as_f64, SensorError, STEFAN_BOLTZMANN_W_M2K4};
use nalgebra::{convert, RealField};

/// The lumped plate model and its state.
#[derive(Debug, Clone, Copy)]
pub struct LumpedPlate<T> {
    spec: SensorSpec,
    temp_k: T,
    eps_sigma: T,
    h_leak: T,
    t_struct_k: T,
    thickness_m: T,
    emitted_j_m2: T,
    leaked_j_m2: T,
}

impl<T: RealField + Copy> LumpedPlate<T> {
    /// Upper bound on sub-steps per call (a call longer than 4096 τ_th/20 is truncated to this many sub-steps;
    /// RK4 is still stable up to h λ = 2.78, i.e. calls up to ≈ 2300 τ_th).
    pub const MAX_SUBSTEPS: usize = 4096;

    /// A plate of `spec` at `initial_k` (K), (1.3).
    pub fn new(spec: &SensorSpec, initial_k: T) -> Result<Self, SensorError> {
        spec.validate()?;
        if !initial_k.is_finite() {
            return Err(SensorError::NonFiniteInput {
                value: as_f64(initial_k),
            });
        }
        if initial_k <= T::zero() {
            return Err(SensorError::NonPositiveTemperature {
                temp_k: as_f64(initial_k),
            });
        }
        Ok(LumpedPlate {
            spec: *spec,
            temp_k: initial_k,
            eps_sigma: convert(spec.coating.emissivity * STEFAN_BOLTZMANN_W_M2K4),
            h_leak: convert(spec.leak_w_m2k()),
            t_struct_k: convert(spec.structure_temp_k),
            thickness_m: convert(spec.thickness_m),
            emitted_j_m2: T::zero(),
            leaked_j_m2: T::zero(),
        })
    }

    /// Plate temperature (K).
    pub fn temp_k(&self) -> T {
        self.temp_k
    }

    /// Energy emitted by the front face so far, ∫ ε σ T⁴ dτ (J/m²).
    pub fn emitted_j_m2(&self) -> T {
        self.emitted_j_m2
    }

    /// Energy lost through the leak so far, ∫ h (T − T_s) dτ (J/m²).
    pub fn leaked_j_m2(&self) -> T {
        self.leaked_j_m2
    }

    /// Heat capacity per unit area d ρ c(T) (J/(m²·K)) at `temp_k`.
    pub fn heat_capacity_j_m2k(&self, temp_k: T) -> T {
        self.thickness_m * self.spec.material.heat_capacity_j_m3k(temp_k)
    }

    /// dT/dτ (K/s) and the emitted and leaked powers (W/m²) at temperature `u` (K) under flux `q` (W/m²).
    fn rhs(&self, u: T, q: T) -> (T, T, T) {
        let rad = self.eps_sigma * u * u * u * u;
        let leak = self.h_leak * (u - self.t_struct_k);
        ((q - rad - leak) / self.heat_capacity_j_m2k(u), rad, leak)
    }

    /// Advances by `dt_s` with the absorbed external flux (excluding emission) going linearly from
    /// `q_abs_start_w_m2` to `q_abs_end_w_m2`.
    pub fn advance(&mut self, dt_s: T, q_abs_start_w_m2: T, q_abs_end_w_m2: T) -> Result<(), SensorError> {
        if !(dt_s > T::zero() && dt_s.is_finite()) {
            return Err(SensorError::InvalidTimeStep { dt_s: as_f64(dt_s) });
        }
        for q in [q_abs_start_w_m2, q_abs_end_w_m2] {
            if !q.is_finite() {
                return Err(SensorError::NonFiniteInput { value: as_f64(q) });
            }
        }
        let four: T = convert(4.0);
        let u = self.temp_k;
        // τ_th = dρc / (4εσT³ + h); sub-step ≤ τ_th/20.
        let tau = self.heat_capacity_j_m2k(u) / (four * self.eps_sigma * u * u * u + self.h_leak + convert(1e-12));
        let n_f = as_f64((dt_s / (tau * convert(0.05))).ceil());
        let n = if n_f.is_finite() && n_f >= 1.0 {
            (n_f as usize).min(Self::MAX_SUBSTEPS)
        } else {
            1
        };
        let h = dt_s / convert(n as f64);
        let half: T = convert(0.5);
        let sixth: T = convert(1.0 / 6.0);
        let two: T = convert(2.0);
        let q_at = |s: T| q_abs_start_w_m2 + (q_abs_end_w_m2 - q_abs_start_w_m2) * (s / dt_s);
        let mut u = self.temp_k;
        let (mut em, mut lk) = (self.emitted_j_m2, self.leaked_j_m2);
        for k in 0..n {
            let s0 = h * convert(k as f64);
            let (k1, r1, l1) = self.rhs(u, q_at(s0));
            let (k2, r2, l2) = self.rhs(u + half * h * k1, q_at(s0 + half * h));
            let (k3, r3, l3) = self.rhs(u + half * h * k2, q_at(s0 + half * h));
            let (k4, r4, l4) = self.rhs(u + h * k3, q_at(s0 + h));
            u += h * sixth * (k1 + two * (k2 + k3) + k4);
            em += h * sixth * (r1 + two * (r2 + r3) + r4);
            lk += h * sixth * (l1 + two * (l2 + l3) + l4);
            if !(u.is_finite() && u > T::zero()) {
                return Err(SensorError::NumericalFailure { node: 0 });
            }
        }
        self.temp_k = u;
        self.emitted_j_m2 = em;
        self.leaked_j_m2 = lk;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::coating::{Coating, EKOM2};
    use crate::sensor::material::ZERO_CELSIUS_K;
    use crate::sensor::preset::drtp1;

    #[test]
    fn closed_form_without_radiation() {
        // ε = 0, c = c0 + c1 θ (θ in °C): dρ [c0 θ + c1 θ²/2] from θ0 to θ equals q t, a quadratic in θ.
        let spec = SensorSpec {
            coating: Coating {
                emissivity: 0.0,
                ..EKOM2
            },
            ..drtp1()
        };
        let (q, t_end, th0) = (1000.0, 600.0, 20.0);
        let mut p = LumpedPlate::<f64>::new(&spec, ZERO_CELSIUS_K + th0).unwrap();
        for _ in 0..60 {
            p.advance(10.0, q, q).unwrap();
        }
        let (d, rho, c0, c1) = (0.3e-3, 8930.0, 389.0, 0.042);
        // c1/2 θ² + c0 θ − (c1/2 θ0² + c0 θ0 + q t/(dρ)) = 0.
        let rhs = c1 / 2.0 * th0 * th0 + c0 * th0 + q * t_end / (d * rho);
        let th = (-c0 + (c0 * c0 + 2.0 * c1 * rhs).sqrt()) / c1;
        // With no radiation the sub-step rule falls back to one RK4 step per call; RK4 error on this smooth
        // quadratic-root solution is ~1e-9 K, so 1e-6 K is a safe bound.
        assert!(
            (p.temp_k() - ZERO_CELSIUS_K - th).abs() < 1e-6,
            "{} vs {}",
            p.temp_k() - ZERO_CELSIUS_K,
            th
        );
    }

    #[test]
    fn energy_balance_with_radiation_and_leak() {
        // dρ ∫c dT = ∫q dt − ∫εσT⁴ dt − ∫h(T − T_s) dt; c linear in T so ∫c dT is exact.
        let spec = drtp1().with_leak(0.01, 280.0).unwrap();
        let t0 = 250.0;
        let mut p = LumpedPlate::<f64>::new(&spec, t0).unwrap();
        let mut absorbed = 0.0;
        for k in 0..300 {
            let (qa, qb) = (
                1300.0 * (k % 60 < 35) as u8 as f64,
                1300.0 * ((k + 1) % 60 < 35) as u8 as f64,
            );
            p.advance(10.0, qa, qb).unwrap();
            absorbed += 0.5 * (qa + qb) * 10.0;
        }
        let enthalpy = |t: f64| {
            let th = t - ZERO_CELSIUS_K;
            0.3e-3 * 8930.0 * (389.0 * th + 0.021 * th * th)
        };
        let stored = enthalpy(p.temp_k()) - enthalpy(t0);
        let residual = stored - (absorbed - p.emitted_j_m2() - p.leaked_j_m2());
        // RK4 integrates T and the losses with the same stages; the residual is the RK4 error, ≪ 1e-6 of the
        // ≈ 2.3 MJ/m² throughput.
        assert!(residual.abs() < 1.0, "residual {residual} J/m²");
        assert!(p.leaked_j_m2() != 0.0);
    }

    #[test]
    fn radiative_equilibrium() {
        // Steady state: q = εσT⁴ → T = (q/εσ)^¼ = (1000/(0.92·5.670374419e-8))^¼ ≈ 373.6 K.
        let mut p = LumpedPlate::<f32>::new(&drtp1(), 300.0).unwrap();
        for _ in 0..200 {
            p.advance(20.0, 1000.0, 1000.0).unwrap();
        }
        let teq = (1000.0f64 / (0.92 * STEFAN_BOLTZMANN_W_M2K4)).powf(0.25);
        // 4000 s ≈ 22 τ_th: transient e^-22 gone; f32 rounding ~1e-4 K.
        assert!((p.temp_k() as f64 - teq).abs() < 1e-2, "{} vs {teq}", p.temp_k());
        assert!(p.advance(0.0, 1.0, 1.0).is_err());
        assert!(p.advance(1.0, f32::INFINITY, 1.0).is_err());
    }
}
