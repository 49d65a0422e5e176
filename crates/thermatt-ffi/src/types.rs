//! The `#[repr(C)]` types of the interface. Angles are degrees, altitudes km, fluxes W/m², times seconds, at the
//! boundary; every field names its unit and frame.

/// The most sensors a context holds.
pub const THERMATT_MAX_SENSORS: usize = 16;

/// The most distinct local minima reported in a result.
pub const THERMATT_MAX_CANDIDATES: usize = 8;

/// Keplerian elements in the dissertation's form (§1.3), in the planet's mean equator and equinox of date.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct thermatt_kepler {
    /// Perigee altitude H_π above the mean radius (km).
    pub perigee_altitude_km: f64,
    /// Apogee altitude H_a above the mean radius (km); equal to the perigee's for a circular orbit.
    pub apogee_altitude_km: f64,
    /// Right ascension of the ascending node Ω (deg).
    pub raan_deg: f64,
    /// Inclination i (deg), in [0, 180].
    pub inclination_deg: f64,
    /// Argument of perigee ω (deg).
    pub arg_perigee_deg: f64,
}

/// A sensor plate: its outward normal in the body frame and its coating.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct thermatt_sensor {
    /// Outward unit normal in the body frame (X_C, Y_C, Z_C); any non-zero length, normalised on input.
    pub normal_body: [f64; 3],
    /// Solar absorptivity A_S, in [0, 1].
    pub absorptivity: f64,
    /// IR emissivity ε, in [0, 1].
    pub emissivity: f64,
}

/// Sensor presets.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum thermatt_preset {
    /// The dissertation's six-face CubeSat (SPEC §7): normals +X, +Y, +Z, −X, −Y, −Z; ЭКОМ-2 (A_S 0.96, ε 0.92).
    Cubesat6 = 0,
}

/// Settings of a solve. Pass NULL for the defaults (`thermatt_solve_options_default`).
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct thermatt_solve_options {
    /// Number of random restarts (default 1000, as in the dissertation).
    pub restarts: u32,
    /// Seed of the restart generator; the same seed gives bit-identical results.
    pub seed: u64,
    /// Albedo model: 0 = the dissertation's (default), 1 = Lambertian quadrature (host builds only; the thumbv7em
    /// build returns `THERMATT_STATUS_UNKNOWN_VALUE`).
    pub albedo_model: u32,
}

/// Why the best descent stopped.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum thermatt_stop_reason {
    /// |∇J| ≤ ε_e (3.79).
    GradientSmall = 0,
    /// Every angle moved by at most ε_r (3.80), or no step lowers J any more.
    AnglesStuck = 1,
    /// The iteration bound was reached.
    MaxIterations = 2,
    /// The Gram matrix was singular and no fall-back step lowered J.
    Singular = 3,
    /// Abandoned by restart pruning (never the best descent's reason in practice).
    Abandoned = 4,
}

/// One distinct local minimum of J.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct thermatt_candidate {
    /// Pitch ϑ (deg), body relative to the orbital frame.
    pub pitch_deg: f64,
    /// Yaw ψ (deg).
    pub yaw_deg: f64,
    /// Roll γ (deg).
    pub roll_deg: f64,
    /// J at the minimum (W²/m⁴).
    pub cost_w2_m4: f64,
}

/// The result of a determination.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct thermatt_result {
    /// Pitch ϑ (deg) of the body frame relative to the orbital frame (n, r, b), in [−90, 90].
    pub pitch_deg: f64,
    /// Yaw ψ (deg), in (−180, 180]; 0 and not determined when `yaw_observable` is false.
    pub yaw_deg: f64,
    /// Roll γ (deg), in (−180, 180].
    pub roll_deg: f64,
    /// Hamilton unit quaternion [w, x, y, z] of the rotation body → orbital (v_orb = q v_body q*), w ≥ 0.
    pub quaternion_wxyz: [f64; 4],
    /// J = Σ (q_model − q_measured)² at the solution (W²/m⁴) (3.5).
    pub cost_w2_m4: f64,
    /// Residual q_model − q_measured per sensor (W/m²); entries past `sensor_count` are 0.
    pub residuals_w_m2: [f64; THERMATT_MAX_SENSORS],
    /// Number of sensors in the solve.
    pub sensor_count: u32,
    /// Bit m set when sensor m was used.
    pub sensor_mask: u32,
    /// `false` in shadow: only planet IR is seen and yaw is held at 0.
    pub yaw_observable: bool,
    /// `true` far from the planet, where rotation about the Sun line is unobservable.
    pub planet_negligible: bool,
    /// `true` when a distinct minimum fits nearly as well as the best (see `candidates`).
    pub ambiguous: bool,
    /// The epoch is in the planet's shadow (1.79).
    pub in_shadow: bool,
    /// Why the best descent stopped.
    pub stop_reason: thermatt_stop_reason,
    /// Flux solve: total descent iterations over all starts. Temperature pipeline: model evaluations (fluxes and
    /// Jacobian of all channels) used by the estimate.
    pub iterations: u32,
    /// Descents run (the warm start counts as one).
    pub restarts: u32,
    /// Number of valid entries in `candidates`.
    pub candidate_count: u32,
    /// The distinct minima, best first.
    pub candidates: [thermatt_candidate; THERMATT_MAX_CANDIDATES],
    /// Temperature pipeline only: why each channel was left out (`thermatt_exclusion`, 0 = used); all 0 for a
    /// solve from fluxes.
    pub exclusions: [u8; THERMATT_MAX_SENSORS],
    /// Temperature pipeline only: the time the estimate describes (s, the caller's clock); 0 for a flux solve.
    pub t_s: f64,
    /// Temperature pipeline only: newest sample time minus `t_s` (s), the inverse solvers' lag; 0 for a flux
    /// solve.
    pub data_age_s: f64,
    /// Temperature pipeline only: `true` when the estimate was warm-started from the previous one.
    pub warm_start: bool,
    /// The information bound and the verdict (issue 12); `assessed` is `false` where they were not computed
    /// (the temperature pipeline, for now).
    pub confidence: thermatt_confidence,
}

/// Why an estimate is not confident (`thermatt_confidence.doubt`), the first that applies in this order.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum thermatt_doubt {
    /// Confident.
    None = 0,
    /// The Fisher information is singular, or the noise level is unknown: no bound.
    NoBound = 1,
    /// The best fit is worse than the noise model allows (J_w per degree of freedom above the bound): the noise
    /// model understates the noise, or the flux model is wrong.
    PoorFit = 2,
    /// A distinct candidate is plausible (likelihood ratio at or above the threshold).
    Rival = 3,
    /// The predicted total 1σ exceeds the bound.
    Imprecise = 4,
}

/// The Cramér–Rao bound at the solution and the verdict built on the candidates' likelihood ratios.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct thermatt_confidence {
    /// The bound and verdict were computed for this result.
    pub assessed: bool,
    /// Confident: no plausible rival, a fit consistent with the noise model and enough precision. When `false`
    /// the estimate is ambiguous or doubtful; see `doubt` and the candidates.
    pub confident: bool,
    /// The fit was weighted by a noise model (`thermatt_set_noise_model`); otherwise, for a flux solve, σ was
    /// estimated from the residual, σ̂² = J/(M − n), and for a pipeline estimate each channel's σ is its inverse
    /// solver's σ_q with the model allowance (5 % of the flux and 5 W/m², in quadrature).
    pub weighted: bool,
    /// A bound is available (`sigma_deg`, `total_sigma_deg`, `condition`, `weak_axis_body` are valid; all 0
    /// otherwise).
    pub has_bound: bool,
    /// Why not confident (`thermatt_doubt`, as its number).
    pub doubt: u32,
    /// Candidates other than the best whose likelihood ratio is at or above the threshold.
    pub plausible_rivals: u32,
    /// Predicted 1σ (deg) of pitch, yaw, roll; 0 for an angle that is not determined (yaw in shadow).
    pub sigma_deg: [f64; 3],
    /// Predicted RMS of the total rotation error (deg).
    pub total_sigma_deg: f64,
    /// Condition number of the Fisher information over the determined angles (1 is ideal).
    pub condition: f64,
    /// Unit body-frame axis about which the rotation is least well determined (sign arbitrary).
    pub weak_axis_body: [f64; 3],
    /// Predicted 1σ of rotation about `weak_axis_body` (deg).
    pub weak_sigma_deg: f64,
    /// J_w of the best over its degrees of freedom (M − n); a large value means a poor fit.
    pub cost_per_dof: f64,
    /// σ̂ (W/m²) behind an unweighted verdict; 0 for a weighted fit or when M − n = 0.
    pub sigma_hat_w_m2: f64,
    /// J_w (dimensionless: Σ ρ of the whitened residuals, or J/σ̂²) of each candidate, best first, as in
    /// `thermatt_result.candidates`.
    pub weighted_costs: [f64; THERMATT_MAX_CANDIDATES],
    /// Likelihood ratio exp(−(J_w − J_w,best)/2) of each candidate against the best (1 for the best).
    pub likelihood_ratios: [f64; THERMATT_MAX_CANDIDATES],
}

impl thermatt_confidence {
    /// Not assessed: all zero.
    pub const NONE: thermatt_confidence = thermatt_confidence {
        assessed: false,
        confident: false,
        weighted: false,
        has_bound: false,
        doubt: thermatt_doubt::NoBound as u32,
        plausible_rivals: 0,
        sigma_deg: [0.0; 3],
        total_sigma_deg: 0.0,
        condition: 0.0,
        weak_axis_body: [0.0; 3],
        weak_sigma_deg: 0.0,
        cost_per_dof: 0.0,
        sigma_hat_w_m2: 0.0,
        weighted_costs: [0.0; THERMATT_MAX_CANDIDATES],
        likelihood_ratios: [0.0; THERMATT_MAX_CANDIDATES],
    };
}

/// The loss of the weighted fit (`thermatt_set_noise_model`).
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum thermatt_loss {
    /// Least squares: maximum likelihood under Gaussian noise.
    LeastSquares = 0,
    /// Huber; parameter k in σ (0 → 1.345, 95 % Gaussian efficiency).
    Huber = 1,
    /// Cauchy; parameter c in σ (0 → 2.385, 95 % Gaussian efficiency).
    Cauchy = 2,
}

/// Why a channel of the temperature pipeline was left out of an estimate (`thermatt_result.exclusions`).
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum thermatt_exclusion {
    /// Used.
    Used = 0,
    /// No sample accepted yet.
    NoData = 1,
    /// The inverse solver is still warming up.
    Warmup = 2,
    /// The estimate time is ahead of the channel's data.
    NotYetEstimated = 3,
    /// The estimate time is older than the kept history.
    TooOld = 4,
    /// NaN or infinite reading or timestamp (an open thermocouple).
    NonFinite = 5,
    /// A reading outside the plausible range (an open thermocouple reading full scale).
    OutOfRange = 6,
    /// A physically impossible jump (a spike).
    ImpossibleStep = 7,
    /// Timestamps repeated or went backwards.
    BadTimestamp = 8,
    /// The channel's data is stale.
    Stale = 9,
    /// The reading is stuck.
    Stuck = 10,
    /// The inverse solver's flux was implausible.
    FluxImplausible = 11,
    /// The channel's residual was an outlier against the others.
    Outlier = 12,
}

/// A plate sensor of the temperature pipeline: a preset plate and its outward normal in the body frame.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct thermatt_channel {
    /// The plate (`thermatt_plate`, as its number): 0 = ДРТП-1 (copper 0.3 mm, one thermocouple), 1 = ДРТП-2
    /// (OTM-931 ceramic 3 mm; the back thermocouple is used).
    pub plate: u32,
    /// Outward normal in the body frame; any non-zero length.
    pub normal_body: [f64; 3],
}

/// Plate presets of the temperature pipeline.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum thermatt_plate {
    /// ДРТП-1: copper 30×30×0.3 mm, ЭКОМ-2 (A_S 0.96, ε 0.92), thermocouple on the plate.
    Drtp1 = 0,
    /// ДРТП-2: OTM-931 30×30×3 mm, ЭКОМ-2, thermocouples on both faces (the back one is used here).
    Drtp2 = 1,
}

/// Settings of the temperature pipeline.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct thermatt_pipeline_config {
    /// Nominal sampling interval of the thermocouples (s), > 0.
    pub sample_interval_s: f64,
    /// Thermocouple noise σ_T after the front end (°C = K, one standard deviation), > 0; sets the inverse
    /// solver's regularisation.
    pub thermocouple_noise_c: f64,
    /// Future steps r of the inverse solver (1..=64): more is smoother and later (lag ≈ (r − ½) Δt).
    pub future_steps: u32,
    /// Random restarts added to a warm start (default 4).
    pub warm_restarts: u32,
    /// Random restarts of a cold solve (default 200).
    pub cold_restarts: u32,
    /// Seed of the restart generator; the same inputs and seed give bit-identical estimates.
    pub seed: u64,
}
