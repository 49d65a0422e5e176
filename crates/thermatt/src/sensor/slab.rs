//! The plate with conduction through its thickness, (1.4)–(1.7), with a radiating front face and an insulated or
//! leaky back face.
//!
//! ## Discretisation
//!
//! Vertex-centred finite volumes on N uniform nodes x_i = i Δx, Δx = d/(N − 1); the end nodes own half cells
//! (w_0 = w_{N−1} = Δx/2, w_i = Δx inside). With N = 1 the single node owns the whole thickness and the model is
//! the lumped plate (1.2). Energy balance of cell i:
//!
//! ```text
//! w_i C(T_i) dT_i/dτ = F_{i−1/2} − F_{i+1/2},      F_{i+1/2} = −λ_{i+1/2} (T_{i+1} − T_i)/Δx
//! F_{−1/2}  = q_abs,ext − ε σ T_0⁴                                   (front, 1.6)
//! F_{N−1/2} = q_back + h (T_{N−1} − T_s)                             (back: 1.7 when q_back = h = 0)
//! ```
//!
//! Time: the θ-method on every flux; θ = ½ (Crank–Nicolson, the default) is second order in Δt, θ = 1
//! (backward Euler) is L-stable for steps longer than the diffusion time d²/a. The half cells make the flux boundary
//! second order in Δx (equivalent to a ghost node). Nonlinearity: Picard iterations with C and λ evaluated at
//! the mid-step temperature ½(Tⁿ + Tⁿ⁺¹) (exact energy for a c(T) linear within a step, since
//! ∫c dT = c(mid)·ΔT then) and Newton linearisation of T⁴ about the current iterate. The tridiagonal system is
//! solved by the Thomas algorithm, O(N), on the stack.

use super::preset::SensorSpec;
use super::{as_f64, SensorError, STEFAN_BOLTZMANN_W_M2K4};
use nalgebra::{convert, RealField};

/// Per-step coefficients of the discrete model, frozen at some temperature profile.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Coeffs<T, const N: usize> {
    /// w_i C(T_i) (J/(m²·K)).
    pub cap: [T; N],
    /// λ_{i−1/2}/Δx (W/(m²·K)), zero for i = 0.
    pub cond_left: [T; N],
    /// λ_{i+1/2}/Δx (W/(m²·K)), zero for i = N − 1.
    pub cond_right: [T; N],
}

/// Geometry, material and boundary constants of an N-node plate, without state.
#[derive(Debug, Clone, Copy)]
pub struct SlabModel<T, const N: usize> {
    spec: SensorSpec,
    dx_m: T,
    width_m: [T; N],
    eps_sigma: T,
    h_back: T,
    t_struct_k: T,
    theta: T,
}

fn at<T: Copy>(a: &[T], i: usize, default: T) -> T {
    a.get(i).copied().unwrap_or(default)
}

/// Thomas algorithm for K right-hand sides sharing one tridiagonal matrix. `None` if a pivot vanishes.
pub(crate) fn thomas<T: RealField + Copy, const N: usize, const K: usize>(
    sub: &[T; N],
    diag: &[T; N],
    sup: &[T; N],
    rhs: &mut [[T; N]; K],
) -> Option<()> {
    let mut cp = [T::zero(); N];
    let mut inv_m = [T::zero(); N];
    let mut prev_cp = T::zero();
    for (((cp, inv), (&a, &b)), &c) in cp
        .iter_mut()
        .zip(inv_m.iter_mut())
        .zip(sub.iter().zip(diag.iter()))
        .zip(sup)
    {
        let m = b - a * prev_cp;
        if m == T::zero() || !m.is_finite() {
            return None;
        }
        *inv = T::one() / m;
        *cp = c * *inv;
        prev_cp = *cp;
    }
    for r in rhs.iter_mut() {
        let mut prev_dp = T::zero();
        for ((d, &a), &inv) in r.iter_mut().zip(sub.iter()).zip(inv_m.iter()) {
            *d = (*d - a * prev_dp) * inv;
            prev_dp = *d;
        }
        let mut next = T::zero();
        for (d, &c) in r.iter_mut().rev().zip(cp.iter().rev()) {
            *d -= c * next;
            next = *d;
        }
    }
    Some(())
}

impl<T: RealField + Copy, const N: usize> SlabModel<T, N> {
    /// Builds the model of `spec` on N nodes (N ≥ 1; N = 1 is the lumped plate).
    pub fn new(spec: &SensorSpec) -> Result<Self, SensorError> {
        spec.validate()?;
        if N == 0 {
            return Err(SensorError::InvalidGrid { nodes: N });
        }
        let d: T = convert(spec.thickness_m);
        let dx_m = if N == 1 { d } else { d / convert(N as f64 - 1.0) };
        let half = dx_m * convert(0.5);
        let width_m: [T; N] = core::array::from_fn(|i| {
            if N == 1 {
                d
            } else if i == 0 || i == N - 1 {
                half
            } else {
                dx_m
            }
        });
        Ok(SlabModel {
            spec: *spec,
            dx_m,
            width_m,
            eps_sigma: convert(spec.coating.emissivity * STEFAN_BOLTZMANN_W_M2K4),
            h_back: convert(spec.leak_w_m2k()),
            t_struct_k: convert(spec.structure_temp_k),
            theta: convert(0.5),
        })
    }

    /// The same model with time weighting θ ∈ [½, 1] (clamped): ½ is Crank–Nicolson (second order, but it
    /// does not damp modes with λΔt ≫ 1, so it rings when Δt exceeds the plate's diffusion time d²/a); 1 is
    /// backward Euler (first order, L-stable). The online inverse uses θ = 1.
    pub fn with_theta(mut self, theta: T) -> Self {
        let half: T = convert(0.5);
        self.theta = if theta.is_finite() {
            theta.max(half).min(T::one())
        } else {
            half
        };
        self
    }

    /// The time weighting θ.
    pub fn theta(&self) -> T {
        self.theta
    }

    /// The sensor this model describes.
    pub fn spec(&self) -> &SensorSpec {
        &self.spec
    }

    /// Node spacing Δx (m); the thickness when N = 1.
    pub fn dx_m(&self) -> T {
        self.dx_m
    }

    /// ε σ (W/(m²·K⁴)) of the front face.
    pub fn eps_sigma(&self) -> T {
        self.eps_sigma
    }

    /// The back-face leak coefficient h = G/A (W/(m²·K)).
    pub fn leak_w_m2k(&self) -> T {
        self.h_back
    }

    /// The structure temperature T_s (K).
    pub fn structure_temp_k(&self) -> T {
        self.t_struct_k
    }

    /// Total heat capacity per unit area Σ w_i C(T_i) (J/(m²·K)) of a profile.
    pub fn heat_capacity_j_m2k(&self, u_k: &[T; N]) -> T {
        let m = &self.spec.material;
        self.width_m
            .iter()
            .zip(u_k)
            .fold(T::zero(), |s, (&w, &u)| s + w * m.heat_capacity_j_m3k(u))
    }

    /// Coefficients with C at the node temperatures and λ at the face temperatures of `u_k`.
    pub(crate) fn coefficients(&self, u_k: &[T; N]) -> Coeffs<T, N> {
        let m = &self.spec.material;
        let half: T = convert(0.5);
        let cap =
            core::array::from_fn(|i| at(&self.width_m, i, T::zero()) * m.heat_capacity_j_m3k(at(u_k, i, T::one())));
        // λ_{i+1/2} at the face temperature ½(T_i + T_{i+1}).
        let face: [T; N] = core::array::from_fn(|i| {
            if i + 1 < N {
                let tf = (at(u_k, i, T::one()) + at(u_k, i + 1, T::one())) * half;
                m.conductivity_w_mk(tf) / self.dx_m
            } else {
                T::zero()
            }
        });
        let cond_left = core::array::from_fn(|i| if i == 0 { T::zero() } else { at(&face, i - 1, T::zero()) });
        Coeffs {
            cap,
            cond_left,
            cond_right: face,
        }
    }

    /// A u: the linear conduction operator Σ λ/Δx (neighbour − self), minus `rprime` u_0 at the front and
    /// h u_{N−1} at the back (W/m²).
    pub(crate) fn apply(&self, co: &Coeffs<T, N>, u: &[T; N], rprime: T) -> [T; N] {
        core::array::from_fn(|i| {
            let ui = at(u, i, T::zero());
            let left = at(u, i.wrapping_sub(1), ui);
            let right = at(u, i + 1, ui);
            let cl = at(&co.cond_left, i, T::zero());
            let cr = at(&co.cond_right, i, T::zero());
            let mut a = cl * (left - ui) + cr * (right - ui);
            if i == 0 {
                a -= rprime * ui;
            }
            if i + 1 == N {
                a -= self.h_back * ui;
            }
            a
        })
    }

    /// The implicit matrix (cap/Δt − θ A) as (sub, diag, sup), with radiation slope `rprime` at the front.
    pub(crate) fn implicit_matrix(&self, co: &Coeffs<T, N>, inv_dt: T, rprime: T) -> ([T; N], [T; N], [T; N]) {
        let half = self.theta;
        let sub = core::array::from_fn(|i| -half * at(&co.cond_left, i, T::zero()));
        let sup = core::array::from_fn(|i| -half * at(&co.cond_right, i, T::zero()));
        let diag = core::array::from_fn(|i| {
            let mut d = at(&co.cap, i, T::zero()) * inv_dt
                + half * (at(&co.cond_left, i, T::zero()) + at(&co.cond_right, i, T::zero()));
            if i == 0 {
                d += half * rprime;
            }
            if i + 1 == N {
                d += half * self.h_back;
            }
            d
        });
        (sub, diag, sup)
    }

    /// One nonlinear θ-step of length `dt_s` from `u_k`, with the θ-weighted absorbed flux `q_front_w_m2`
    /// (excluding emission) and θ-weighted extra back-face loss `q_back_w_m2`.
    ///
    /// `guess` seeds the Picard iteration (use `u_k` if nothing better is known); at most `max_iter` iterations,
    /// stopping when the largest change is below 16 ulp at 300 K. Returns the new profile and the iteration count.
    pub(crate) fn nonlinear_step(
        &self,
        u_k: &[T; N],
        guess: &[T; N],
        dt_s: T,
        q_front_w_m2: T,
        q_back_w_m2: T,
        max_iter: usize,
    ) -> Result<([T; N], usize), SensorError> {
        let tol_k = picard_tol::<T>();
        let half: T = convert(0.5);
        let four: T = convert(4.0);
        let three: T = convert(3.0);
        let inv_dt = T::one() / dt_s;
        let mut cur = *guess;
        let mut iters = 0;
        while iters < max_iter.max(1) {
            iters += 1;
            let mid: [T; N] = core::array::from_fn(|i| (at(u_k, i, T::one()) + at(&cur, i, T::one())) * half);
            let co = self.coefficients(&mid);
            let ts = at(&cur, 0, T::one());
            let ts3 = ts * ts * ts;
            // εσT⁴ ≈ εσT*⁴ + 4εσT*³ (T − T*) = R' T − 3εσT*⁴.
            let rprime = four * self.eps_sigma * ts3;
            let affine_new = -three * self.eps_sigma * ts3 * ts;
            let u0 = at(u_k, 0, T::one());
            let rad_old = self.eps_sigma * u0 * u0 * u0 * u0;
            let (sub, diag, sup) = self.implicit_matrix(&co, inv_dt, rprime);
            // Increment form (cap/Δt − θA) δ = A uⁿ + f: the right side is built from differences, which keeps
            // f32 accurate when λ/Δx ≫ cap/Δt (the thin, conductive plates here).
            let mut rhs = [self.apply(&co, u_k, T::zero())];
            if let Some(r0) = rhs[0].first_mut() {
                // (1−θ) R(uⁿ) + θ [R(T*) + R'(uⁿ⁺¹ − T*)] with uⁿ⁺¹ = uⁿ + δ: the δ part sits in the matrix.
                let th = self.theta;
                *r0 += q_front_w_m2 - (T::one() - th) * rad_old - th * (rprime * u0 + affine_new);
            }
            if let Some(rl) = rhs[0].last_mut() {
                *rl += -q_back_w_m2 + self.h_back * self.t_struct_k;
            }
            thomas(&sub, &diag, &sup, &mut rhs).ok_or(SensorError::NumericalFailure { node: 0 })?;
            let [delta] = rhs;
            let next: [T; N] = core::array::from_fn(|i| at(u_k, i, T::zero()) + at(&delta, i, T::zero()));
            let mut change = T::zero();
            for (i, (&a, &b)) in next.iter().zip(cur.iter()).enumerate() {
                if !a.is_finite() || a <= T::zero() {
                    return Err(SensorError::NumericalFailure { node: i });
                }
                change = change.max((a - b).abs());
            }
            cur = next;
            if change <= tol_k {
                break;
            }
        }
        Ok((cur, iters))
    }
}

/// A default Picard tolerance: 16 ulp at 300 K in the working precision (≈ 6·10⁻⁴ K in f32, 10⁻¹² K in f64).
pub(crate) fn picard_tol<T: RealField + Copy>() -> T {
    convert::<f64, T>(300.0 * 16.0) * T::default_epsilon()
}

fn check_finite<T: RealField + Copy>(x: T) -> Result<T, SensorError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(SensorError::NonFiniteInput { value: as_f64(x) })
    }
}

/// The forward 1-D plate: an N-node temperature profile advanced by nonlinear Crank–Nicolson steps.
#[derive(Debug, Clone, Copy)]
pub struct Slab<T, const N: usize> {
    model: SlabModel<T, N>,
    temps_k: [T; N],
    time_s: f64,
    /// Largest Picard iteration count in the last step.
    last_iterations: usize,
}

impl<T: RealField + Copy, const N: usize> Slab<T, N> {
    /// Maximum Picard iterations per step.
    pub const MAX_PICARD: usize = 20;

    /// A plate of `spec` at uniform temperature `initial_k` (K), (1.5) with φ = const.
    pub fn new(spec: &SensorSpec, initial_k: T) -> Result<Self, SensorError> {
        let model = SlabModel::new(spec)?;
        let t0 = check_finite(initial_k)?;
        if t0 <= T::zero() {
            return Err(SensorError::NonPositiveTemperature { temp_k: as_f64(t0) });
        }
        Ok(Slab {
            model,
            temps_k: [t0; N],
            time_s: 0.0,
            last_iterations: 0,
        })
    }

    /// The same plate with time weighting θ (see [`SlabModel::with_theta`]); the default is ½ (Crank–Nicolson).
    pub fn with_theta(mut self, theta: T) -> Self {
        self.model = self.model.with_theta(theta);
        self
    }

    /// The model constants.
    pub fn model(&self) -> &SlabModel<T, N> {
        &self.model
    }

    /// Node temperatures (K), front (x = 0) first.
    pub fn temperatures_k(&self) -> &[T; N] {
        &self.temps_k
    }

    /// Elapsed simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Picard iterations used by the last step.
    pub fn last_iterations(&self) -> usize {
        self.last_iterations
    }

    /// Front-face temperature T(0, τ) (K).
    pub fn front_k(&self) -> T {
        at(&self.temps_k, 0, T::zero())
    }

    /// Back-face temperature T(d, τ) (K).
    pub fn back_k(&self) -> T {
        self.temps_k.last().copied().unwrap_or_else(T::zero)
    }

    /// Temperature at depth `x_m` (m) from the front face, by linear interpolation between nodes (second order,
    /// like the scheme); `x_m` is clamped to [0, d].
    pub fn temperature_at(&self, x_m: T) -> T {
        if N == 1 {
            return self.front_k();
        }
        let d: T = convert(self.model.spec.thickness_m);
        let x = x_m.max(T::zero()).min(d);
        let s = x / self.model.dx_m;
        let i = as_f64(s.floor()).max(0.0) as usize;
        let i = i.min(N - 2);
        let frac = s - convert(i as f64);
        let a = at(&self.temps_k, i, T::zero());
        let b = at(&self.temps_k, i + 1, a);
        a + (b - a) * frac
    }

    /// Advances by `dt_s` with the absorbed external flux (excluding emission) going linearly from
    /// `q_abs_start_w_m2` to `q_abs_end_w_m2`, and an extra back-face loss going linearly from `q_back_start_w_m2`
    /// to `q_back_end_w_m2` (0 for the insulated back of (1.7); the §3.2.1 leak test uses 0.1 q).
    pub fn advance(
        &mut self,
        dt_s: T,
        q_abs_start_w_m2: T,
        q_abs_end_w_m2: T,
        q_back_start_w_m2: T,
        q_back_end_w_m2: T,
    ) -> Result<(), SensorError> {
        if !(dt_s > T::zero() && dt_s.is_finite()) {
            return Err(SensorError::InvalidTimeStep { dt_s: as_f64(dt_s) });
        }
        for q in [q_abs_start_w_m2, q_abs_end_w_m2, q_back_start_w_m2, q_back_end_w_m2] {
            check_finite(q)?;
        }
        let th = self.model.theta;
        let w = |a: T, b: T| a * (T::one() - th) + b * th;
        let (next, it) = self.model.nonlinear_step(
            &self.temps_k,
            &self.temps_k,
            dt_s,
            w(q_abs_start_w_m2, q_abs_end_w_m2),
            w(q_back_start_w_m2, q_back_end_w_m2),
            Self::MAX_PICARD,
        )?;
        self.temps_k = next;
        self.last_iterations = it;
        self.time_s += as_f64(dt_s);
        Ok(())
    }
}

impl<T: RealField + Copy, const N: usize> crate::integrity::Visit for SlabModel<T, N> {
    fn visit<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        let SlabModel {
            spec,
            dx_m,
            width_m,
            eps_sigma,
            h_back,
            t_struct_k,
            theta,
        } = self;
        crate::integrity::Visit::visit(spec, v);
        v.real(dx_m);
        crate::integrity::reals(width_m, v);
        for x in [eps_sigma, h_back, t_struct_k, theta] {
            v.real(x);
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::sensor::coating::Coating;
    use crate::sensor::material::Material;
    use crate::sensor::preset::{drtp2, SensorSpec};
    use std::eprintln;

    /// A constant-property, non-radiating 3 mm plate (OTM-931 at 20 °C values), for exact solutions.
    fn linear_plate() -> SensorSpec {
        SensorSpec {
            material: Material::constant("const", 2680.0, 690.0, 20.9),
            coating: Coating {
                emissivity: 0.0,
                ..crate::sensor::coating::EKOM2
            },
            ..drtp2()
        }
    }

    /// Exact series solution, constant flux q on x = 0, insulated x = L, initial T0 (Carslaw & Jaeger §3.3):
    /// T = T0 + qL/k [αt/L² + 1/3 − x/L + x²/(2L²) − (2/π²) Σ cos(nπx/L) exp(−n²π²αt/L²)/n²].
    fn exact_step(q: f64, k: f64, alpha: f64, l: f64, x: f64, t: f64) -> f64 {
        let pi = core::f64::consts::PI;
        let xi = x / l;
        let mut s = 0.0;
        for n in 1..400 {
            let n = n as f64;
            s += (n * pi * xi).cos() * (-n * n * pi * pi * alpha * t / (l * l)).exp() / (n * n);
        }
        q * l / k * (alpha * t / (l * l) + 1.0 / 3.0 - xi + xi * xi / 2.0 - 2.0 / (pi * pi) * s)
    }

    /// Ramp flux q = b t: Duhamel's integral of the step solution,
    /// T = T0 + bL/k [αt²/(2L²) + (1/3 − x/L + x²/(2L²)) t − (2/π²) Σ cos(nπx/L) L²(1 − e^{−n²π²αt/L²})/(n⁴π²α)].
    fn exact_ramp(b: f64, k: f64, alpha: f64, l: f64, x: f64, t: f64) -> f64 {
        let pi = core::f64::consts::PI;
        let xi = x / l;
        let mut s = 0.0;
        for n in 1..400 {
            let n = n as f64;
            let lam = n * n * pi * pi * alpha / (l * l);
            s += (n * pi * xi).cos() * (1.0 - (-lam * t).exp()) / (lam * n * n);
        }
        b * l / k * (alpha * t * t / (2.0 * l * l) + (1.0 / 3.0 - xi + xi * xi / 2.0) * t - 2.0 / (pi * pi) * s)
    }

    const T0: f64 = 293.15;

    fn run<const N: usize>(steps: usize, t_end: f64, q: impl Fn(f64) -> f64) -> Slab<f64, N> {
        let mut s = Slab::<f64, N>::new(&linear_plate(), T0).unwrap();
        let dt = t_end / steps as f64;
        for k in 0..steps {
            s.advance(dt, q(k as f64 * dt), q((k + 1) as f64 * dt), 0.0, 0.0)
                .unwrap();
        }
        s
    }

    fn ramp(t: f64) -> f64 {
        1e3 * t
    }

    fn step(_t: f64) -> f64 {
        1e4
    }

    /// A smooth flux compatible with the initial state (q(0) = 0), period 1 s ≈ diffusion time.
    fn wave(t: f64) -> f64 {
        1e4 * (2.0 * core::f64::consts::PI * t).sin().powi(2)
    }

    fn max_err<const N: usize>(s: &Slab<f64, N>, t: f64, ramp: bool) -> f64 {
        let (k, alpha, l) = (20.9, 20.9 / (2680.0 * 690.0), 3e-3);
        let dx = l / (N as f64 - 1.0);
        let mut e: f64 = 0.0;
        for (i, &u) in s.temperatures_k().iter().enumerate() {
            let x = i as f64 * dx;
            let ex = if ramp {
                exact_ramp(1e3, k, alpha, l, x, t)
            } else {
                exact_step(1e4, k, alpha, l, x, t)
            };
            e = e.max((u - T0 - ex).abs());
        }
        e
    }

    #[test]
    fn spatial_order_is_two() {
        // Constant flux 10 kW/m², t = 0.5 s ≈ 0.6 diffusion times; Δt = 1 ms so the time error (~1e-7 K at
        // second order) is far below the Δx errors being compared.
        let t = 0.5;
        let e5 = max_err(&run::<5>(500, t, step), t, false);
        let e9 = max_err(&run::<9>(500, t, step), t, false);
        let e17 = max_err(&run::<17>(500, t, step), t, false);
        let p1 = (e5 / e9).log2();
        let p2 = (e9 / e17).log2();
        eprintln!("dx order: errors {e5:.3e} {e9:.3e} {e17:.3e} K, orders {p1:.3} {p2:.3}");
        // Second-order scheme: observed order 1.8–2.2 (the band the issue asks for).
        assert!((1.8..=2.2).contains(&p1), "orders {p1} {p2}, errors {e5} {e9} {e17}");
        assert!((1.8..=2.2).contains(&p2), "orders {p1} {p2}, errors {e5} {e9} {e17}");
    }

    #[test]
    fn temporal_order_is_two() {
        // Smooth non-polynomial flux sin²(2πt) (q(0) = 0, so CN keeps its order), t = 1.3 s, N = 9 fixed:
        // compare against a Δt-converged run of the same grid so that only the time error remains.
        let t = 1.3;
        let reference = run::<9>(8192, t, wave);
        let err = |steps: usize| {
            let s = run::<9>(steps, t, wave);
            s.temperatures_k()
                .iter()
                .zip(reference.temperatures_k())
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        };
        let (e1, e2, e3) = (err(26), err(52), err(104));
        let p1 = (e1 / e2).log2();
        let p2 = (e2 / e3).log2();
        eprintln!("dt order: errors {e1:.3e} {e2:.3e} {e3:.3e} K, orders {p1:.3} {p2:.3}");
        assert!((1.8..=2.2).contains(&p1), "orders {p1} {p2}, errors {e1} {e2} {e3}");
        assert!((1.8..=2.2).contains(&p2), "orders {p1} {p2}, errors {e1} {e2} {e3}");
    }

    #[test]
    fn ramp_matches_exact_series() {
        // Ramp flux 1 kW/m²/s over 2 s: N = 17, Δt = 5 ms. Expected error: spatial (e17 of the step test scaled
        // to this flux, ~1e-4 K) plus temporal (< 1e-5 K); 1 mK bounds both with margin.
        let t = 2.0;
        let s = run::<17>(400, t, ramp);
        let e = max_err(&s, t, true);
        assert!(e < 1e-3, "{e}");
        // Not trivially small either: the mean rise is q̄ t/(ρ c d) = 1000·2/(2680·690·0.003) ≈ 0.36 K.
        assert!(s.front_k() - T0 > 0.3);
    }

    #[test]
    fn energy_is_conserved_with_radiation() {
        // Radiating drtp2 with constant properties: C Σ w_i ΔT_i = ∫q dt − ∫εσT_0⁴ dt (trapezoid, as CN).
        let spec = SensorSpec {
            material: Material::constant("const", 2680.0, 690.0, 20.9),
            ..drtp2()
        };
        let mut s = Slab::<f64, 11>::new(&spec, T0).unwrap();
        let model = *s.model();
        let e0 = model.heat_capacity_j_m2k(s.temperatures_k()) * T0;
        let mut emitted = 0.0;
        let dt = 2.0;
        for _ in 0..500 {
            let r0 = model.eps_sigma() * s.front_k().powi(4);
            s.advance(dt, 1000.0, 1000.0, 0.0, 0.0).unwrap();
            let r1 = model.eps_sigma() * s.front_k().powi(4);
            emitted += 0.5 * (r0 + r1) * dt;
        }
        let e1: f64 = s
            .temperatures_k()
            .iter()
            .enumerate()
            .map(|(i, &u)| if i == 0 || i == 10 { 0.15e-3 } else { 0.3e-3 } * 2680.0 * 690.0 * u)
            .sum();
        let balance = (e1 - e0) - (1000.0 * 1000.0 - emitted);
        // Converged Picard: balance to rounding of ~1e6 J/m² sums (1e-6 relative is generous).
        assert!(balance.abs() < 1.0, "balance {balance} J/m² of {}", e1 - e0);
    }

    #[test]
    fn n1_is_lumped_and_f32_matches_f64() {
        let spec = drtp2();
        // Δt = 5 s is ≈ 6 diffusion times: backward Euler, since CN would ring (λΔt ≈ 10⁴ for the top mode).
        let mut a = Slab::<f64, 1>::new(&spec, 250.0).unwrap().with_theta(1.0);
        let mut b = Slab::<f32, 21>::new(&spec, 250.0).unwrap().with_theta(1.0);
        let mut c = Slab::<f64, 21>::new(&spec, 250.0).unwrap().with_theta(1.0);
        for _ in 0..600 {
            a.advance(5.0, 1200.0, 1200.0, 0.0, 0.0).unwrap();
            b.advance(5.0, 1200.0, 1200.0, 0.0, 0.0).unwrap();
            c.advance(5.0, 1200.0, 1200.0, 0.0, 0.0).unwrap();
        }
        // The 3 mm ceramic is nearly isothermal at these time scales: back−front difference q d/(2λ) ≈ 0.1 K,
        // so N = 1 and N = 21 back temperatures agree within 0.2 K.
        assert!((a.back_k() - c.back_k()).abs() < 0.2, "{} {}", a.back_k(), c.back_k());
        assert!(
            (b.back_k() as f64 - c.back_k()).abs() < 0.05,
            "{} {}",
            b.back_k(),
            c.back_k()
        );
        assert!(c.front_k() > c.back_k(), "{} {}", c.front_k(), c.back_k());
        let mid = c.temperature_at(1.5e-3);
        assert!(mid < c.front_k() && mid > c.back_k());
    }

    #[test]
    fn rejects_bad_input() {
        let mut s = Slab::<f64, 5>::new(&drtp2(), 300.0).unwrap();
        assert!(s.advance(-1.0, 0.0, 0.0, 0.0, 0.0).is_err());
        assert!(s.advance(1.0, f64::NAN, 0.0, 0.0, 0.0).is_err());
        assert!(Slab::<f64, 5>::new(&drtp2(), f64::NAN).is_err());
        assert!(Slab::<f64, 0>::new(&drtp2(), 300.0).is_err());
        assert_eq!(s.back_k(), 300.0);
    }
}
