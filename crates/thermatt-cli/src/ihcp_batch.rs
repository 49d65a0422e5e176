//! Host-side batch reference for the boundary IHCP: whole-record Tikhonov regularisation with the discrepancy
//! principle (Tikhonov & Arsenin; Morozov), solved by Gauss–Newton on the nonlinear plate model.
//!
//! Unknowns: the flux q_k, constant on each sample interval (k = 1..K). Functional
//!
//! ```text
//! J_α(q) = Σ_i (Y_i − T_i(q))² + α Σ_k (q_{k+1} − q_k)²          (first-order smoothing)
//! ```
//!
//! * T(q): the same finite-volume plate as the online estimator (backward Euler at the sampling step, nonlinear
//!   c(T), λ(T), ε σ T⁴), run over the whole record.
//! * Gauss–Newton with an approximate Jacobian: the Toeplitz pulse response of the model linearised at the
//!   record's mean temperature (radiative equilibrium there). The residual is always the full nonlinear one, so
//!   the fixed point is the nonlinear Tikhonov solution; the approximation only affects the convergence rate.
//! * α from the discrepancy principle: α is chosen by bisection on log α so that the linearised residual
//!   satisfies ‖Y − T‖² = τ² M σ_T² (τ = 1.1, M readings, σ_T from the thermocouple noise), at the first Gauss–Newton step
//!   and again once the iterate has settled (step 4); in between α is held, so the iteration converges to the
//!   nonlinear Tikhonov solution of that α instead of chasing a moving target.
//!
//! Dense normal equations (K × K Cholesky): fine for K ≲ 2000 on a host; this is a reference, not flight code.

use thermatt::sensor::{SensorSpec, Slab};

/// Morozov safety factor τ in ‖Y − T‖² = τ² M σ².
pub const DISCREPANCY_TAU: f64 = 1.1;

/// Nodes of the batch model (same as the online ДРТП-2 model).
pub const BATCH_NODES: usize = 11;

/// Result of a batch inversion.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchResult {
    /// Flux per interval (W/m²), interval k = [t_k, t_{k+1}].
    pub flux_w_m2: Vec<f64>,
    /// Chosen regularisation parameter α (K²/(W/m²)²).
    pub alpha: f64,
    /// Final RMS residual (K).
    pub rms_residual_k: f64,
    /// Gauss–Newton iterations done.
    pub iterations: usize,
}

/// Back-face temperatures (K) at the sample times for interval fluxes `q` (BATCH_NODES-node backward Euler).
pub fn forward_back_k(spec: &SensorSpec, t_s: &[f64], q: &[f64], initial_k: f64) -> Result<Vec<f64>, String> {
    let mut s = Slab::<f64, BATCH_NODES>::new(spec, initial_k)
        .map_err(|e| e.to_string())?
        .with_theta(1.0);
    let mut out = vec![s.back_k()];
    for (w, &qk) in t_s.windows(2).zip(q) {
        s.advance(w[1] - w[0], qk, qk, 0.0, 0.0).map_err(|e| e.to_string())?;
        out.push(s.back_k());
    }
    Ok(out)
}

/// In-place Cholesky of a dense symmetric positive-definite n × n matrix (row-major); returns L in the lower
/// triangle.
fn cholesky(a: &mut [f64], n: usize) -> Result<(), String> {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return Err(format!("normal matrix not positive definite at {j}"));
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    Ok(())
}

fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Tikhonov + discrepancy inversion of back-face readings `y_k` (K) at times `t_s` (uniform step assumed for the
/// Jacobian), noise `sigma_k` (K), starting from the uniform profile at `y_k[0]`.
pub fn tikhonov(spec: &SensorSpec, t_s: &[f64], y_k: &[f64], sigma_k: f64) -> Result<BatchResult, String> {
    let m = y_k.len();
    if m < 3 || t_s.len() != m {
        return Err("need at least three readings with matching times".into());
    }
    if sigma_k.is_nan() || sigma_k <= 0.0 {
        return Err("the discrepancy principle needs sigma > 0".into());
    }
    let k = m - 1;
    let dt = (t_s[m - 1] - t_s[0]) / k as f64;
    // Pulse response φ_j = ∂T_{i}/∂q_{i−j} at the mean temperature, from radiative equilibrium there.
    let t_mean = y_k.iter().sum::<f64>() / m as f64;
    let eq = spec.coating.emissivity * thermatt::sensor::STEFAN_BOLTZMANN_W_M2K4 * t_mean.powi(4);
    let times: Vec<f64> = (0..=k).map(|i| i as f64 * dt).collect();
    let base = forward_back_k(spec, &times, &vec![eq; k], t_mean)?;
    let mut pulse = vec![eq; k];
    pulse[0] += 1.0;
    let resp = forward_back_k(spec, &times, &pulse, t_mean)?;
    let phi: Vec<f64> = resp.iter().zip(&base).map(|(a, b)| a - b).collect(); // phi[i] for reading i
                                                                              // J[i][c] (readings i = 1..m−1 → rows 0..k−1, columns c = 0..k−1): φ[i − c] for i ≥ c + 1.
    let jac = |row: usize, col: usize| if row >= col { phi[row - col + 1] } else { 0.0 };
    let mut jtj = vec![0.0; k * k];
    for a in 0..k {
        for b in a..k {
            let mut s = 0.0;
            for row in b..k {
                s += jac(row, a) * jac(row, b);
            }
            jtj[a * k + b] = s;
            jtj[b * k + a] = s;
        }
    }
    // DᵀD for first differences.
    let dtd = |a: usize, b: usize| -> f64 {
        if a == b {
            if a == 0 || a == k - 1 {
                1.0
            } else {
                2.0
            }
        } else if a.abs_diff(b) == 1 {
            -1.0
        } else {
            0.0
        }
    };
    // Morozov's principle with the customary safety factor τ = 1.1 (Engl, Hanke & Neubauer 1996, §4.3):
    // ‖r‖² = τ² M σ². τ > 1 keeps α out of the flat, noise-dominated part of the residual curve.
    let target = DISCREPANCY_TAU * DISCREPANCY_TAU * k as f64 * sigma_k * sigma_k;
    let mut q = vec![0.0; k];
    let mut alpha = 1e-6;
    let mut rms = f64::NAN;
    let mut iterations = 0;
    for gn in 0..8 {
        iterations += 1;
        let model = forward_back_k(spec, t_s, &q, y_k[0])?;
        let r: Vec<f64> = y_k[1..].iter().zip(&model[1..]).map(|(y, t)| y - t).collect();
        rms = (r.iter().map(|v| v * v).sum::<f64>() / k as f64).sqrt();
        let jtr: Vec<f64> = (0..k).map(|c| (c..k).map(|row| jac(row, c) * r[row]).sum()).collect();
        // Solve for the new q directly: (JᵀJ + αDᵀD) q_new = Jᵀ r + JᵀJ q.
        let jtj_q: Vec<f64> = (0..k).map(|a| (0..k).map(|b| jtj[a * k + b] * q[b]).sum()).collect();
        let solve = |alpha: f64| -> Result<(Vec<f64>, f64), String> {
            let mut a = jtj.clone();
            for i in 0..k {
                for j in i.saturating_sub(1)..(i + 2).min(k) {
                    a[i * k + j] += alpha * dtd(i, j);
                }
            }
            cholesky(&mut a, k)?;
            let mut x: Vec<f64> = jtr.iter().zip(&jtj_q).map(|(u, v)| u + v).collect();
            cholesky_solve(&a, k, &mut x);
            // Linearised residual: r − J (x − q).
            let dq: Vec<f64> = x.iter().zip(&q).map(|(a, b)| a - b).collect();
            let mut res = 0.0;
            for (row, &r_row) in r.iter().enumerate() {
                let jd: f64 = (0..=row).map(|c| jac(row, c) * dq[c]).sum();
                res += (r_row - jd).powi(2);
            }
            Ok((x, res))
        };
        if gn == 0 || gn == 4 {
            // Bisection on log10 α over [−8, 12] for residual² = M σ².
            let (mut lo, mut hi) = (-8.0f64, 12.0f64);
            for _ in 0..30 {
                let mid = 0.5 * (lo + hi);
                let (_, res) = solve(10f64.powf(mid))?;
                if res > target {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            alpha = 10f64.powf(0.5 * (lo + hi));
        }
        let (x, _) = solve(alpha)?;
        let change = x.iter().zip(&q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        q = x;
        if gn >= 4 && change < 0.01 {
            break;
        }
    }
    Ok(BatchResult {
        flux_w_m2: q,
        alpha,
        rms_residual_k: rms,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use thermatt::sensor::drtp2;

    #[test]
    fn recovers_a_smooth_flux_from_noisy_back_temperatures() {
        // Truth from the 21-node CN forward model at 0.1 s (finer than the 11-node BE batch model), 400 s at
        // 5 s; noise σ = 0.05 K from a fixed LCG (uniform, scaled to σ).
        let spec = drtp2();
        let q = |t: f64| 600.0 + 400.0 * (t / 400.0 * core::f64::consts::PI).sin();
        let n = 81;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 5.0).collect();
        let qs: Vec<f64> = t.iter().map(|&x| q(x)).collect();
        let clean = crate::commands::simulate_sensor::simulate(&spec, &t, &qs, 290.0, 0.0).unwrap();
        let mut seed = 12345u64;
        let sigma = 0.05;
        let y: Vec<f64> = clean
            .iter()
            .map(|&(b, _)| {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                b + u * sigma * 12f64.sqrt()
            })
            .collect();
        let res = tikhonov(&spec, &t, &y, sigma).unwrap();
        let mut s = 0.0;
        for (i, qk) in res.flux_w_m2.iter().enumerate().skip(4) {
            s += (qk - q(t[i] + 2.5)).powi(2);
        }
        let rms = (s / (res.flux_w_m2.len() - 4) as f64).sqrt();
        // Discrepancy: residual RMS ≈ τ σ (within 30 %: K = 80 readings).
        assert!(
            (res.rms_residual_k / (DISCREPANCY_TAU * sigma) - 1.0).abs() < 0.3,
            "{res:?}"
        );
        // σ_T = 0.05 K on C/Δt ≈ 1100 W/(m²K) gives ≈ 55 W/m² per unregularised step; the smoothed solution
        // must be far better: ≤ 3 % of the 1000 W/m² peak.
        assert!(rms < 30.0, "rms {rms}");
    }
}
