//! `thermatt ihcp`: absorbed external flux (1.12) from a sensor's temperature trace, with the online
//! sequential estimator of `thermatt::ihcp`.

use crate::csv::{write_out, Table};
use std::path::PathBuf;
use thermatt::ihcp::{choose_future_steps, BeckConfig, Flags, Sample, SequentialBeck};
use thermatt::sensor::material::ZERO_CELSIUS_K;
use thermatt::sensor::{preset, SensorSpec};

/// Capacity R (largest r) of the CLI estimators.
pub const MAX_FUTURE_STEPS: usize = 64;
/// Nodes of the ДРТП-2 inverse model (Δx = 0.3 mm).
pub const DRTP2_NODES: usize = 11;

/// Arguments of `thermatt ihcp`.
#[derive(Debug, Clone, clap::Args)]
pub struct IhcpArgs {
    /// Sensor preset: drtp1 or drtp2.
    #[arg(long)]
    pub sensor: String,
    /// Input CSV: `time_s,temperature_c` (drtp1) or `time_s,back_temperature_c[,front_temperature_c]` (drtp2).
    #[arg(long)]
    pub input: PathBuf,
    /// Thermocouple noise σ_T (°C = K), one standard deviation; sets the regularisation.
    #[arg(long = "noise-c", default_value_t = 0.05)]
    pub noise_c: f64,
    /// ADC quantum of the readings (K); adds Δ²/12 to the noise variance.
    #[arg(long = "quantum-c", default_value_t = 0.0)]
    pub quantum_c: f64,
    /// Target σ_q (W/m²) used to choose the number of future steps r from σ_T.
    #[arg(long = "target-sigma", default_value_t = 5.0)]
    pub target_sigma_w_m2: f64,
    /// Override r (future steps, 1..=64) instead of choosing it from σ_T.
    #[arg(long = "future-steps")]
    pub future_steps: Option<usize>,
    /// Ignore the front thermocouple of drtp2 even if the file has it.
    #[arg(long = "back-only", default_value_t = false)]
    pub back_only: bool,
    /// Output CSV `time_s,absorbed_flux_w_m2,sigma_w_m2` (stdout if omitted).
    #[arg(long)]
    pub output: Option<PathBuf>,
}

/// One output row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluxRow {
    /// Mid-interval time (s).
    pub time_s: f64,
    /// Absorbed external flux (W/m²).
    pub absorbed_flux_w_m2: f64,
    /// σ_q (W/m²).
    pub sigma_w_m2: f64,
    /// Estimate flags.
    pub flags: Flags,
}

/// Summary of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IhcpSummary {
    /// r used.
    pub future_steps: usize,
    /// Nominal Δt (s), the median interval of the input.
    pub nominal_dt_s: f64,
    /// Latency (r − ½) Δt (s).
    pub latency_s: f64,
    /// Rejected samples.
    pub rejected: usize,
}

fn median_dt(t: &[f64]) -> Result<f64, String> {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).filter(|v| *v > 0.0).collect();
    if d.is_empty() {
        return Err("need at least two increasing timestamps".into());
    }
    d.sort_by(f64::total_cmp);
    Ok(d[d.len() / 2])
}

fn run_with<const N: usize>(
    spec: &SensorSpec,
    cfg_base: BeckConfig,
    args: &IhcpArgs,
    t: &[f64],
    back_c: &[f64],
    front_c: Option<&[f64]>,
) -> Result<(Vec<FluxRow>, IhcpSummary), String> {
    let r = match args.future_steps {
        Some(r) => r,
        None => {
            let t_ref = back_c.first().copied().unwrap_or(20.0) + ZERO_CELSIUS_K;
            choose_future_steps::<f64, N, MAX_FUTURE_STEPS>(spec, cfg_base, t_ref, args.target_sigma_w_m2)
                .map_err(|e| e.to_string())?
        }
    };
    let cfg = BeckConfig {
        future_steps: r,
        ..cfg_base
    };
    let mut est = SequentialBeck::<f64, N, MAX_FUTURE_STEPS>::new(spec, cfg).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    let mut rejected = 0;
    for (i, (&ti, &yb)) in t.iter().zip(back_c).enumerate() {
        let front_k = front_c.and_then(|f| f.get(i)).map(|v| v + ZERO_CELSIUS_K);
        let o = est.push(Sample {
            t_s: ti,
            temp_k: yb + ZERO_CELSIUS_K,
            front_k,
        });
        if o.flags.contains(Flags::REJECTED) {
            rejected += 1;
            eprintln!(
                "thermatt ihcp: sample {i} at t = {ti} s rejected (flags {:#06x})",
                o.flags.0
            );
        }
        if let Some(e) = o.estimate {
            rows.push(FluxRow {
                time_s: e.t_s(),
                absorbed_flux_w_m2: e.absorbed_flux_w_m2,
                sigma_w_m2: e.sigma_w_m2,
                flags: e.flags,
            });
        }
    }
    Ok((
        rows,
        IhcpSummary {
            future_steps: r,
            nominal_dt_s: cfg.nominal_dt_s,
            latency_s: est.latency_s(),
            rejected,
        },
    ))
}

/// Runs the estimator over a parsed input table (the testable core of the command).
pub fn estimate(args: &IhcpArgs, input: &Table) -> Result<(Vec<FluxRow>, IhcpSummary), String> {
    let spec = preset::by_name(&args.sensor).ok_or_else(|| format!("unknown sensor `{}`", args.sensor))?;
    let t = input.values("time_s")?;
    let dt = median_dt(&t)?;
    let mut cfg = BeckConfig::new(&spec, dt, args.noise_c, 1);
    cfg.quantum_k = args.quantum_c;
    match spec.name {
        "drtp1" => {
            let y = input.values("temperature_c")?;
            run_with::<1>(&spec, cfg, args, &t, &y, None)
        }
        _ => {
            let y = input.values("back_temperature_c")?;
            let front = if args.back_only || input.column("front_temperature_c").is_none() {
                cfg.use_front = false;
                None
            } else {
                Some(input.values("front_temperature_c")?)
            };
            run_with::<DRTP2_NODES>(&spec, cfg, args, &t, &y, front.as_deref())
        }
    }
}

/// `thermatt ihcp`.
pub fn run(args: &IhcpArgs) -> Result<(), String> {
    let text = std::fs::read_to_string(&args.input).map_err(|e| format!("{}: {e}", args.input.display()))?;
    let input = Table::parse(&text)?;
    let (rows, s) = estimate(args, &input)?;
    let table = Table {
        comments: vec![
            format!(
                "thermatt ihcp --sensor {} --input {} --noise-c {}",
                args.sensor,
                args.input.display(),
                args.noise_c
            ),
            format!(
                "sequential function specification: r = {}, dt = {} s, latency (r - 1/2) dt = {} s, rejected {}",
                s.future_steps, s.nominal_dt_s, s.latency_s, s.rejected
            ),
            "absorbed external flux, excluding the sensor's own emission (1.12); time_s = interval midpoint".into(),
        ],
        header: vec!["time_s".into(), "absorbed_flux_w_m2".into(), "sigma_w_m2".into()],
        rows: rows
            .iter()
            .map(|r| vec![r.time_s, r.absorbed_flux_w_m2, r.sigma_w_m2])
            .collect(),
    };
    write_out(args.output.as_deref(), &table.render())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(sensor: &str, noise: f64, quantum: f64) -> IhcpArgs {
        IhcpArgs {
            sensor: sensor.into(),
            input: PathBuf::from("-"),
            noise_c: noise,
            quantum_c: quantum,
            target_sigma_w_m2: 5.0,
            future_steps: None,
            back_only: false,
            output: None,
        }
    }

    /// RMS of (estimate − interval-mean true flux) after `skip_s`; the true flux is linear between rows, so
    /// its interval mean is the mean of the two rows around the midpoint.
    fn rms(text: &str, sensor: &str, noise: f64, quantum: f64, skip_s: f64) -> (f64, f64, IhcpSummary) {
        let table = Table::parse(text).unwrap();
        let (rows, s) = estimate(&args(sensor, noise, quantum), &table).unwrap();
        let t = table.values("time_s").unwrap();
        let q = table.values("true_flux_w_m2").unwrap();
        let (mut sum, mut n, mut peak) = (0.0, 0, 0.0f64);
        for r in rows.iter().filter(|r| r.time_s > skip_s) {
            let i = t.iter().position(|&ti| ti > r.time_s).unwrap();
            let truth = 0.5 * (q[i - 1] + q[i]);
            sum += (r.absorbed_flux_w_m2 - truth).powi(2);
            n += 1;
            peak = peak.max((r.absorbed_flux_w_m2 - truth).abs());
        }
        ((sum / n as f64).sqrt(), peak, s)
    }

    #[test]
    fn fixtures_replay_within_three_percent() {
        // The dissertation needs flux errors ≤ ±3 % (SPEC §1); peaks: 1000 W/m² (triangle), 1518 W/m² (orbit).
        let cases = [
            (
                include_str!("../../../../fixtures/ihcp/drtp1_triangle.csv"),
                "drtp1",
                0.05,
                0.02,
                1000.0,
            ),
            (
                include_str!("../../../../fixtures/ihcp/drtp1_orbit.csv"),
                "drtp1",
                0.05,
                0.02,
                1518.0,
            ),
            (
                include_str!("../../../../fixtures/ihcp/drtp2_triangle.csv"),
                "drtp2",
                0.02,
                0.01,
                1000.0,
            ),
            (
                include_str!("../../../../fixtures/ihcp/drtp2_orbit.csv"),
                "drtp2",
                0.02,
                0.01,
                1518.0,
            ),
        ];
        for (text, sensor, noise, quantum, peak_q) in cases {
            let (e, peak, s) = rms(text, sensor, noise, quantum, 60.0);
            eprintln!("{sensor}: rms {e:.2} W/m², peak {peak:.1} W/m², r = {}", s.future_steps);
            assert!(e < 0.03 * peak_q, "{sensor}: rms {e}");
            assert_eq!(s.rejected, 0);
        }
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let t = Table::parse("time_s,temperature_c\n0,20\n").unwrap();
        assert!(estimate(&args("drtp1", 0.05, 0.0), &t).is_err());
        let t = Table::parse("time_s,back_temperature_c\n0,20\n1,20\n").unwrap();
        assert!(estimate(&args("drtp3", 0.05, 0.0), &t).is_err());
        assert!(estimate(&args("drtp1", 0.05, 0.0), &t).is_err());
        assert!(estimate(&args("drtp2", 0.05, 0.0), &t).is_ok());
        assert!(Table::parse("time_s\nx\n").is_err());
    }
}
