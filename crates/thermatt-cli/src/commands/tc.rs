//! `thermatt tc --type {K,T} (--emf-mv X [--cold-junction-c Y] | --temperature-c T) [--json]`: NIST ITS-90
//! thermocouple conversion for ground use (the physics is `thermatt::thermocouple`).

use super::CommandError;
use thermatt::thermocouple::ThermocoupleType;

/// Thermocouple type on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TcType {
    /// Type K (chromel–alumel).
    #[value(name = "K", alias = "k")]
    K,
    /// Type T (copper–constantan).
    #[value(name = "T", alias = "t")]
    T,
}

impl From<TcType> for ThermocoupleType {
    fn from(t: TcType) -> Self {
        match t {
            TcType::K => ThermocoupleType::K,
            TcType::T => ThermocoupleType::T,
        }
    }
}

/// Arguments of `thermatt tc`.
#[derive(Debug, clap::Args)]
pub struct TcArgs {
    /// Thermocouple type.
    #[arg(long = "type", value_enum)]
    pub tc_type: TcType,
    /// Measured EMF (mV); converted to the hot-junction temperature.
    #[arg(
        long,
        allow_hyphen_values = true,
        required_unless_present = "temperature_c",
        conflicts_with = "temperature_c"
    )]
    pub emf_mv: Option<f64>,
    /// Cold-junction (terminal) temperature (°C) for compensation; 0 °C if absent.
    #[arg(
        long,
        allow_hyphen_values = true,
        requires = "emf_mv",
        conflicts_with = "temperature_c"
    )]
    pub cold_junction_c: Option<f64>,
    /// Hot-junction temperature (°C); converted to the EMF against a 0 °C reference.
    #[arg(long, allow_hyphen_values = true)]
    pub temperature_c: Option<f64>,
    /// Print `{"temperature_c": …}` or `{"emf_mv": …}` instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The result of a conversion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TcResult {
    /// Hot-junction temperature (°C).
    TemperatureC(f64),
    /// EMF against a 0 °C reference junction (mV).
    EmfMv(f64),
}

/// Performs the conversion the arguments ask for.
pub fn convert(args: &TcArgs) -> Result<TcResult, CommandError> {
    let tc = ThermocoupleType::from(args.tc_type);
    let err = |e: thermatt::thermocouple::ThermocoupleError| CommandError(e.to_string());
    match (args.emf_mv, args.temperature_c) {
        (Some(e), None) => {
            let t = match args.cold_junction_c {
                Some(cj) => tc.compensated_temperature_c(e, cj),
                None => tc.temperature_c(e),
            };
            t.map(TcResult::TemperatureC).map_err(err)
        }
        (None, Some(t)) => tc.emf_mv(t).map(TcResult::EmfMv).map_err(err),
        _ => Err(CommandError("give exactly one of --emf-mv or --temperature-c".into())),
    }
}

/// Runs `thermatt tc`.
pub fn run(args: &TcArgs) -> Result<(), CommandError> {
    let (key, value, unit) = match convert(args)? {
        TcResult::TemperatureC(t) => ("temperature_c", t, "°C"),
        TcResult::EmfMv(e) => ("emf_mv", e, "mV"),
    };
    if args.json {
        let mut map = serde_json::Map::new();
        let number = serde_json::Number::from_f64(value)
            .ok_or_else(|| CommandError(format!("{key} = {value} is not a JSON number")))?;
        map.insert(key.to_string(), serde_json::Value::Number(number));
        let text = serde_json::to_string(&map).map_err(|e| CommandError(format!("JSON output: {e}")))?;
        println!("{text}");
    } else {
        println!("{key} = {value:.6} {unit}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(tc_type: TcType, emf_mv: Option<f64>, cj: Option<f64>, t: Option<f64>) -> TcArgs {
        TcArgs {
            tc_type,
            emf_mv,
            cold_junction_c: cj,
            temperature_c: t,
            json: true,
        }
    }

    #[test]
    fn conversions() {
        let TcResult::EmfMv(e) = convert(&args(TcType::K, None, None, Some(100.0))).unwrap() else {
            panic!()
        };
        assert!((e - 4.096).abs() < 5e-4);
        let TcResult::TemperatureC(t) = convert(&args(TcType::K, Some(3.096), Some(25.0), None)).unwrap() else {
            panic!()
        };
        assert!((t - 100.0).abs() < 0.02, "{t}");
        let err = convert(&args(TcType::T, Some(30.0), None, None)).unwrap_err();
        assert!(err.0.contains("30"), "{err}");
    }

    #[test]
    fn parses_the_documented_command_line() {
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            a: TcArgs,
        }
        let c = Cli::try_parse_from([
            "tc",
            "--type",
            "T",
            "--emf-mv",
            "-1.5",
            "--cold-junction-c",
            "-10",
            "--json",
        ])
        .unwrap();
        assert_eq!(c.a.tc_type, TcType::T);
        assert_eq!(c.a.emf_mv, Some(-1.5));
        assert_eq!(c.a.cold_junction_c, Some(-10.0));
        assert!(Cli::try_parse_from(["tc", "--type", "K"]).is_err());
        assert!(Cli::try_parse_from(["tc", "--type", "K", "--emf-mv", "1", "--temperature-c", "2"]).is_err());
        assert!(Cli::try_parse_from(["tc", "--type", "K", "--temperature-c", "2", "--cold-junction-c", "2"]).is_err());
    }
}
