//! `thermatt simulate-sensor`: a sensor's temperature trace from an absorbed-flux history (forward models of
//! `thermatt::sensor`), optionally with thermocouple noise and quantisation.

use crate::csv::{write_out, Table};
use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::PathBuf;
use thermatt::sensor::material::ZERO_CELSIUS_K;
use thermatt::sensor::{preset, LumpedPlate, SensorSpec, Slab, Thermocouples};

/// Nodes of the ДРТП-2 forward model (Δx = 0.15 mm), finer than the inverse's 11.
pub const FORWARD_NODES: usize = 21;
/// Largest internal step of the ДРТП-2 forward model (s): Fourier number a h/Δx² ≈ 0.05.
pub const FORWARD_MAX_STEP_S: f64 = 0.1;

/// Arguments of `thermatt simulate-sensor`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateSensorArgs {
    /// Sensor preset: drtp1 or drtp2.
    #[arg(long)]
    pub sensor: String,
    /// Flux CSV `time_s,absorbed_flux_w_m2` (linear between rows); output is sampled at these times.
    #[arg(long)]
    pub flux: PathBuf,
    /// Initial (uniform) temperature (°C).
    #[arg(long = "initial-c", default_value_t = 20.0)]
    pub initial_c: f64,
    /// Extra back-face loss as a fraction of the absorbed flux (the §3.2.1 leak test uses 0.1; drtp2 only).
    #[arg(long = "back-leak-fraction", default_value_t = 0.0)]
    pub back_leak_fraction: f64,
    /// Thermocouple noise σ (K) added to the output.
    #[arg(long = "noise-c", default_value_t = 0.0)]
    pub noise_c: f64,
    /// Quantum (K) the noisy readings are rounded to (0: none).
    #[arg(long = "quantum-c", default_value_t = 0.0)]
    pub quantum_c: f64,
    /// RNG seed for the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output CSV (stdout if omitted).
    #[arg(long)]
    pub output: Option<PathBuf>,
}

/// Gaussian noise source (Box–Muller on xoshiro256++).
pub struct Gauss(Xoshiro256PlusPlus);

impl Gauss {
    /// Seeded source.
    pub fn new(seed: u64) -> Self {
        Gauss(Xoshiro256PlusPlus::seed_from_u64(seed))
    }
    fn uniform(&mut self) -> f64 {
        ((self.0.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// One standard normal deviate.
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }
}

/// Clean simulated temperatures (K) at the flux file's times: (measured, front) per row.
pub fn simulate(
    spec: &SensorSpec,
    t_s: &[f64],
    q_w_m2: &[f64],
    initial_k: f64,
    back_leak_fraction: f64,
) -> Result<Vec<(f64, f64)>, String> {
    let mut out = Vec::with_capacity(t_s.len());
    match spec.thermocouples {
        Thermocouples::Plate => {
            let mut p = LumpedPlate::<f64>::new(spec, initial_k).map_err(|e| e.to_string())?;
            out.push((p.temp_k(), p.temp_k()));
            for (t, q) in t_s.windows(2).zip(q_w_m2.windows(2)) {
                p.advance(t[1] - t[0], q[0], q[1]).map_err(|e| e.to_string())?;
                out.push((p.temp_k(), p.temp_k()));
            }
        }
        Thermocouples::FrontAndBack => {
            let mut p = Slab::<f64, FORWARD_NODES>::new(spec, initial_k).map_err(|e| e.to_string())?;
            out.push((p.back_k(), p.front_k()));
            for (t, q) in t_s.windows(2).zip(q_w_m2.windows(2)) {
                let dt = t[1] - t[0];
                let n = (dt / FORWARD_MAX_STEP_S).ceil().max(1.0) as usize;
                let h = dt / n as f64;
                for k in 0..n {
                    let qa = q[0] + (q[1] - q[0]) * (k as f64 / n as f64);
                    let qb = q[0] + (q[1] - q[0]) * ((k + 1) as f64 / n as f64);
                    p.advance(h, qa, qb, back_leak_fraction * qa, back_leak_fraction * qb)
                        .map_err(|e| e.to_string())?;
                }
                out.push((p.back_k(), p.front_k()));
            }
        }
    }
    Ok(out)
}

/// Builds the output table (°C) from a parsed flux table.
pub fn simulate_table(args: &SimulateSensorArgs, flux: &Table) -> Result<Table, String> {
    let spec = preset::by_name(&args.sensor).ok_or_else(|| format!("unknown sensor `{}`", args.sensor))?;
    if args.back_leak_fraction != 0.0 && spec.thermocouples != Thermocouples::FrontAndBack {
        return Err("--back-leak-fraction applies to the 1-D plate (drtp2) only".into());
    }
    if !(args.back_leak_fraction.is_finite() && args.noise_c >= 0.0 && args.quantum_c >= 0.0) {
        return Err("leak fraction must be finite, noise and quantum non-negative".into());
    }
    let t = flux.values("time_s")?;
    let q = flux.values("absorbed_flux_w_m2")?;
    if !t.windows(2).all(|w| w[1] > w[0]) || t.iter().any(|v| !v.is_finite()) {
        return Err("flux times must increase".into());
    }
    let clean = simulate(&spec, &t, &q, args.initial_c + ZERO_CELSIUS_K, args.back_leak_fraction)?;
    let mut g = Gauss::new(args.seed);
    let mut read = |v_k: f64| {
        let v = v_k - ZERO_CELSIUS_K + args.noise_c * g.normal();
        if args.quantum_c > 0.0 {
            (v / args.quantum_c).round() * args.quantum_c
        } else {
            v
        }
    };
    let two = spec.thermocouples == Thermocouples::FrontAndBack;
    let rows = t
        .iter()
        .zip(&clean)
        .map(|(&ti, &(m, f))| {
            if two {
                vec![ti, read(m), read(f)]
            } else {
                vec![ti, read(m)]
            }
        })
        .collect();
    let header = if two {
        vec![
            "time_s".into(),
            "back_temperature_c".into(),
            "front_temperature_c".into(),
        ]
    } else {
        vec!["time_s".into(), "temperature_c".into()]
    };
    let model = if two {
        format!("1-D Crank-Nicolson, {FORWARD_NODES} nodes, internal step <= {FORWARD_MAX_STEP_S} s")
    } else {
        "lumped (1.2), RK4 with sub-steps <= tau/20".to_string()
    };
    Ok(Table {
        comments: vec![
            format!(
                "thermatt simulate-sensor --sensor {} --flux {} --initial-c {} --noise-c {} --quantum-c {} --seed {}",
                args.sensor,
                args.flux.display(),
                args.initial_c,
                args.noise_c,
                args.quantum_c,
                args.seed
            ),
            format!("forward model: {model}; back-leak fraction {}", args.back_leak_fraction),
        ],
        header,
        rows,
    })
}

/// `thermatt simulate-sensor`.
pub fn run(args: &SimulateSensorArgs) -> Result<(), String> {
    let text = std::fs::read_to_string(&args.flux).map_err(|e| format!("{}: {e}", args.flux.display()))?;
    let table = simulate_table(args, &Table::parse(&text)?)?;
    write_out(args.output.as_deref(), &table.render())
}
