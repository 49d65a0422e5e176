//! The on-target scenario, shared by the QEMU binary (which prints its events over semihosting) and the host-side
//! check (which runs the same code in f32 on the host and compares).
//!
//! * [`run_ihcp`]: six emulated MAX31856 chips replay the ДРТП-1 orbit trace (`fixtures/ihcp/drtp1_orbit.csv`,
//!   sunlit and eclipse arcs), channel c starting [`CHANNEL_OFFSET_SAMPLES`]·c samples into it; the real driver
//!   (continuous mode) and the acquisition layer sample them every 5 s; a [`TemperatureSink`] feeds one
//!   `thermatt::ihcp::PlateEstimator<f32>` per channel and reports each flux estimate.
//! * [`SolveCase`]: a dissertation reference case, its fluxes from the forward model at the true attitude, and
//!   the attitude solver `thermatt::attitude::solve` in f32, cold (random restarts) or warm (one start).
//!
//! * [`run_estimator`]: the real pipeline. Six emulated MAX31856 chips replay the six plates of a window of the
//!   case-2 pass (`fixtures/passes/case2-orbit.toml`, pass time 0–1500 s from the ascending node: sunlit, then shadow from
//!   1300 s;
//!   `firmware/data/case2_window.csv`), the driver and the acquisition layer sample them at 1 Hz, and an
//!   [`EstimatorSink`] feeds the core `thermatt::estimator::Estimator<f32, _>`, which estimates the attitude every
//!   10 s as `thermatt run` does on the host.

use core::convert::Infallible;
use core::fmt;

use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::attitude::{solve_faithful, AttitudeError, PlateModel, Problem, RestartConfig, Solution};
use thermatt::epoch::{EpochError, EpochGeometry};
use thermatt::estimator::{
    Channel, EpochProvider, Estimate, Estimator, EstimatorConfig, EstimatorError, OrbitSource, StartKind, SunSource,
};
use thermatt::flux::{
    absorbed, cubesat6, AlbedoModel, CompactEpochContext, FluxEnvironment, FluxError, FluxSample, Plate,
};
use thermatt::frames::{Attitude, FramesError};
use thermatt::ihcp::{choose_future_steps, BeckConfig, IhcpError, PlateEstimator, Sample, PLATE_R_MAX};
use thermatt::nalgebra::Matrix3;
use thermatt::orbit::{KeplerOrbit, OrbitElements, OrbitError, OrbitState};
use thermatt::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use thermatt::sun::{FluxDistance, SunError, SunModel};

use crate::acquisition::{Acquisition, ChannelSample, MonotonicClock, TemperatureSink};
use crate::drivers::max31856::{self, Averaging, Config, MainsFilter, Max31856, OpenCircuitDetection, TcType};
use crate::emulator::{EmulatedMax31856, SimClock, SimDelay, Trace};
use crate::frontend::ThermocoupleFrontEnd;
use embedded_hal::delay::DelayNs;

/// Channels of the run (one per CubeSat face).
pub const CHANNELS: usize = 6;
/// Trace offset between consecutive channels (samples).
pub const CHANNEL_OFFSET_SAMPLES: usize = 50;
/// Acquisition rounds (5 s each: 5000 s, most of one 5400 s orbit, through sunlight and eclipse).
pub const ROUNDS: usize = 1000;
/// Cold-junction temperature of the emulated chips (°C).
pub const COLD_JUNCTION_C: f32 = 21.5;
/// Reading noise the estimators assume (K): the fixture's σ = 0.05 K.
pub const SIGMA_T_K: f64 = 0.05;
/// Reading quantum (K): the fixture's 0.02 K (the chip's 2⁻⁷ °C is finer).
pub const QUANTUM_K: f64 = 0.02;
/// Random restarts of the cold solve (the dissertation's 1000).
pub const COLD_RESTARTS: usize = 1000;
/// Seed of the cold solve's restarts.
pub const SEED: u64 = 2020;
/// Flux noise target for the choice of r (W/m²), as the host `thermatt ihcp` default.
pub const TARGET_SIGMA_W_M2: f64 = 5.0;

/// Errors of the demo scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DemoError {
    /// IHCP configuration.
    Ihcp(IhcpError),
    /// Orbit.
    Orbit(OrbitError),
    /// Sun.
    Sun(SunError),
    /// Epoch geometry.
    Epoch(EpochError),
    /// Flux model.
    Flux(FluxError),
    /// Angles.
    Frames(FramesError),
    /// Attitude solver.
    Attitude(AttitudeError),
    /// The MAX31856 driver (on the emulated, infallible bus only `NotReady` can occur).
    Driver(max31856::Error<Infallible>),
    /// The end-to-end estimator.
    Estimator(EstimatorError),
    /// Fewer front-ends than channels were built.
    Channels,
}

impl fmt::Display for DemoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DemoError::Ihcp(e) => write!(f, "ihcp: {e}"),
            // `Display`, not `Debug`, throughout: the derived `Debug` of the core's error types would link
            // ≈ 5 KB of formatting code into the firmware.
            DemoError::Orbit(e) => write!(f, "orbit: {e}"),
            DemoError::Sun(e) => write!(f, "sun: {e}"),
            DemoError::Epoch(e) => write!(f, "epoch: {e}"),
            DemoError::Flux(e) => write!(f, "flux: {e}"),
            DemoError::Frames(e) => write!(f, "frames: {e}"),
            DemoError::Attitude(e) => write!(f, "attitude: {e}"),
            DemoError::Driver(max31856::Error::NotReady { cr0 }) => {
                write!(f, "MAX31856: conversion not done (CR0 {cr0:#04x})")
            }
            DemoError::Driver(max31856::Error::Comm(e)) => match *e {},
            DemoError::Estimator(e) => write!(f, "estimator: {e}"),
            DemoError::Channels => f.write_str("front-end array incomplete"),
        }
    }
}

impl DemoError {
    /// The error's kind, without its values: what a firmware that links no float formatting prints (the host
    /// run of the same code shows the whole error through `Display`).
    pub fn kind(&self) -> &'static str {
        match self {
            DemoError::Ihcp(_) => "ihcp",
            DemoError::Orbit(_) => "orbit",
            DemoError::Sun(_) => "sun",
            DemoError::Epoch(_) => "epoch",
            DemoError::Flux(_) => "flux",
            DemoError::Frames(_) => "frames",
            DemoError::Attitude(_) => "attitude",
            DemoError::Driver(_) => "MAX31856 driver",
            DemoError::Estimator(_) => "estimator",
            DemoError::Channels => "front-end array incomplete",
        }
    }
}

macro_rules! from_error {
    ($($t:ty => $v:ident),*) => {$(
        impl From<$t> for DemoError {
            fn from(e: $t) -> Self {
                DemoError::$v(e)
            }
        }
    )*};
}
from_error!(IhcpError => Ihcp, OrbitError => Orbit, SunError => Sun, EpochError => Epoch, FluxError => Flux,
    FramesError => Frames, AttitudeError => Attitude, max31856::Error<Infallible> => Driver,
    EstimatorError => Estimator);

/// One flux estimate of one channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IhcpEvent {
    /// Channel.
    pub channel: usize,
    /// Time the estimate is attributed to (s): the middle of its interval.
    pub t_s: f64,
    /// Absorbed external flux (W/m²).
    pub flux_w_m2: f32,
    /// Its σ (W/m²).
    pub sigma_w_m2: f32,
    /// `thermatt::ihcp::Flags` bits.
    pub flags: u16,
}

/// What [`run_ihcp`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IhcpSummary {
    /// Acquisition rounds.
    pub rounds: u64,
    /// Rounds missed by the schedule.
    pub missed: u64,
    /// Samples delivered to the sink.
    pub samples: u32,
    /// Channel reads that produced no sample.
    pub channel_errors: u32,
    /// Samples the estimators rejected.
    pub rejected: u32,
    /// Estimates produced.
    pub estimates: u32,
    /// Future steps r used.
    pub future_steps: usize,
}

/// Builds the run's IHCP estimators (ДРТП-1, lumped, r from σ_T and the 5 W/m² target) into `slot` (static
/// storage on a target); returns r.
pub fn ihcp_estimators_into(slot: &mut [Option<PlateEstimator<f32>>; CHANNELS]) -> Result<usize, DemoError> {
    let spec = thermatt::sensor::drtp1();
    let mut cfg = BeckConfig::new(&spec, Trace::DRTP1_ORBIT.dt_us as f64 * 1e-6, SIGMA_T_K, 1);
    cfg.quantum_k = QUANTUM_K;
    let r = choose_future_steps::<f32, 1, PLATE_R_MAX>(&spec, cfg, 7.0 + 273.15, TARGET_SIGMA_W_M2 as f32)?;
    cfg.future_steps = r;
    for s in slot.iter_mut() {
        *s = Some(PlateEstimator::new(&spec, cfg)?);
    }
    Ok(r)
}

/// The acquisition layer's sink in this run: one plate estimator per channel.
#[derive(Debug)]
pub struct PlateSink<'a, F> {
    estimators: &'a mut [Option<PlateEstimator<f32>>; CHANNELS],
    report: F,
    summary: IhcpSummary,
}

impl<F: FnMut(&IhcpEvent)> TemperatureSink for PlateSink<'_, F> {
    fn accept(&mut self, s: &ChannelSample) {
        self.summary.samples += 1;
        let Some(Some(est)) = self.estimators.get_mut(s.channel) else {
            return;
        };
        let out = est.push(Sample::new(s.t_s(), s.temperature_k));
        if out.flags.contains(thermatt::ihcp::Flags::REJECTED) {
            self.summary.rejected += 1;
        }
        if let Some(e) = out.estimate {
            self.summary.estimates += 1;
            (self.report)(&IhcpEvent {
                channel: s.channel,
                t_s: e.t_s(),
                flux_w_m2: e.absorbed_flux_w_m2,
                sigma_w_m2: e.sigma_w_m2,
                flags: e.flags.0,
            });
        }
    }
}

/// Runs the emulated acquisition + IHCP pipeline, calling `report` for every flux estimate.
pub fn run_ihcp<F: FnMut(&IhcpEvent)>(
    estimators: &mut [Option<PlateEstimator<f32>>; CHANNELS],
    future_steps: usize,
    report: F,
) -> Result<IhcpSummary, DemoError> {
    let clock = SimClock::new();
    let trace = Trace::DRTP1_ORBIT;
    let config = Config {
        thermocouple: TcType::K,
        averaging: Averaging::One,
        filter: MainsFilter::Hz50,
        open_circuit: OpenCircuitDetection::Enabled,
    };
    let mut devices = heapless::Vec::<_, CHANNELS>::new();
    for c in 0..CHANNELS {
        let mut dev = Max31856::new(EmulatedMax31856::new(
            &clock,
            trace,
            c * CHANNEL_OFFSET_SAMPLES,
            COLD_JUNCTION_C,
        ));
        dev.configure(config)?;
        let dev = dev.into_continuous().map_err(|e| e.error)?;
        if devices.push(dev).is_err() {
            break;
        }
    }
    let Ok(mut front_ends) = devices.into_array::<CHANNELS>() else {
        return Err(DemoError::Channels);
    };
    let mut sink = PlateSink {
        estimators,
        report,
        summary: IhcpSummary {
            future_steps,
            ..IhcpSummary::default()
        },
    };
    let mut acq = Acquisition::<CHANNELS>::new(trace.dt_us);
    let mut delay = SimDelay(&clock);
    let mut clk = &clock;
    for _ in 0..ROUNDS {
        if let Some(round) = acq.poll(&mut front_ends, &mut clk, &mut delay, &mut sink) {
            sink.summary.channel_errors += round.results.iter().filter(|r| r.is_err()).count() as u32;
        }
        let next = acq.next_due_us().unwrap_or(0);
        clock.advance_us(next.saturating_sub(clock.get_us()));
    }
    let mut summary = sink.summary;
    summary.rounds = acq.rounds();
    summary.missed = acq.missed_rounds();
    Ok(summary)
}

/// The channel slots of the on-target estimator (≈ 10 KB in f32: static storage on a target).
pub type ChannelSlots = [Option<Channel<f32>>; CHANNELS];
/// The estimator of the on-target pipeline: f32, seeded xoshiro restarts, the compact flux context (quadrature
/// table capacity 0: the dissertation albedo model, which the pass uses) and [`CHANNELS`] channel slots in
/// caller storage, so that the estimator itself is a few hundred bytes.
pub type FwEstimator<'a> = Estimator<f32, Xoshiro256PlusPlus, 0, &'a mut ChannelSlots>;
/// Acquisition rounds of the estimator run (1 s each: the whole case-2 window).
pub const WINDOW_ROUNDS: usize = 1500;
/// Estimate every this many rounds (the pass's `estimate_every_s` = 10 s).
pub const ESTIMATE_EVERY_ROUNDS: usize = 10;
/// The pass's `[estimator]` settings: future steps r, warm and cold restarts, seed.
pub const PASS_FUTURE_STEPS: usize = 10;
/// Warm restarts (`case2-orbit.toml`).
pub const PASS_WARM_RESTARTS: usize = 4;
/// Warm restarts on target: none, only the descent from the previous solution (the 2 M instruction budget of a
/// warm estimate; the pass's 4 random restarts cost ≈ 4 × more, see `docs/PERFORMANCE.md`).
pub const FW_WARM_RESTARTS: usize = 0;
/// The firmware's evaluation budget per estimate (`EstimatorConfig::max_evaluations`): above the cold estimate's
/// ≈ 5 100 evaluations (200 restarts), so it never binds on this pass, and it caps an estimate at ≈ 8 000 ×
/// 47 500 instructions + the fixed overhead ≈ 0.38 G (≈ 2.9 s at 168 MHz): the watchdog period can be set from
/// it (docs/RELIABILITY.md, "Bounded time").
pub const FW_MAX_EVALUATIONS: usize = 8000;
/// Cold restarts (`case2-orbit.toml`).
pub const PASS_COLD_RESTARTS: usize = 200;
/// Seed of the estimator's restarts (`case2-orbit.toml`).
pub const PASS_SEED: u64 = 1;
/// The pass's reading noise σ_T (K) and quantum (K).
pub const PASS_SIGMA_K: f64 = 0.05;
/// The pass's reading quantum (K).
pub const PASS_QUANTUM_K: f64 = 0.01;
/// The pass's true attitude (orbital frame fixed), (ϑ, ψ, γ) in degrees.
pub const PASS_TRUTH_DEG: [f32; 3] = [50.0, 50.0, 50.0];

/// The epoch provider of `case2-orbit.toml`: Kepler orbit 400 × 600 km, Ω 40°, i 50°, ω 60°, estimator time 0 at
/// the ascending node; equinox Sun (Δt = 0); dissertation S₀ and albedo model.
pub fn case2_provider() -> Result<EpochProvider, DemoError> {
    let planet = Planet::Earth;
    let orbit = KeplerOrbit::new(
        OrbitElements::from_km_deg(400.0, 600.0, 40.0, 50.0, 60.0),
        &planet.constants(),
    )?;
    let t0 = orbit.time_since_node_at_arg_latitude(0.0)?;
    Ok(EpochProvider {
        planet,
        orbit: OrbitSource::Kepler {
            orbit,
            time_since_node_at_zero_s: t0,
        },
        sun: SunSource::Equinox {
            days_since_vernal_equinox_at_zero: 0.0,
        },
        solar_constant_w_m2: SOLAR_CONSTANT_DISSERTATION_W_M2,
        flux_distance: FluxDistance::Mean,
        albedo_model: AlbedoModel::Dissertation,
    })
}

/// The pass's estimator, its channel slots in `slots` (static storage on a target): six ДРТП-1 channels on the
/// CubeSat faces (+X +Y +Z −X −Y −Z), the pass's noise, r, restarts and seed, as `thermatt run` configures it,
/// except that a warm estimate adds no random restarts ([`FW_WARM_RESTARTS`]). Not inlined, so that the channels'
/// construction temporaries leave the stack with it.
#[inline(never)]
pub fn case2_estimator(slots: &mut ChannelSlots) -> Result<FwEstimator<'_>, DemoError> {
    case2_estimator_in(slots, case2_config())
}

/// The configuration of [`case2_estimator`]: the pass's sample interval, r and restarts (warm: [`FW_WARM_RESTARTS`]),
/// the default protection.
pub fn case2_config() -> EstimatorConfig<f32> {
    let dt_s = Trace::CASE2_WINDOW_DT_US as f64 * 1e-6;
    let mut cfg = EstimatorConfig::<f32>::for_interval(dt_s, PASS_FUTURE_STEPS);
    cfg.warm_restarts = FW_WARM_RESTARTS;
    cfg.cold_restarts = PASS_COLD_RESTARTS;
    cfg.max_evaluations = FW_MAX_EVALUATIONS;
    cfg
}

/// [`case2_estimator`] with any channel storage and configuration `cfg` (e.g. owned slots, so that the estimator
/// can be copied: the fault-injection harness's checkpoints).
pub fn case2_estimator_in<C>(
    slots: C,
    cfg: EstimatorConfig<f32>,
) -> Result<Estimator<f32, Xoshiro256PlusPlus, 0, C>, DemoError>
where
    C: AsRef<[Option<Channel<f32>>]> + AsMut<[Option<Channel<f32>>]>,
{
    let provider = case2_provider()?;
    let dt_s = Trace::CASE2_WINDOW_DT_US as f64 * 1e-6;
    let mut est = Estimator::with_storage(slots, provider, cfg, Xoshiro256PlusPlus::seed_from_u64(PASS_SEED));
    let spec = thermatt::sensor::drtp1();
    let mut beck = BeckConfig::new(&spec, dt_s, PASS_SIGMA_K, PASS_FUTURE_STEPS);
    beck.quantum_k = PASS_QUANTUM_K;
    for p in cubesat6::<f32>() {
        est.add_channel(&spec, p.normal_body(), beck)?;
    }
    Ok(est)
}

/// The compact f32 flux context and B (equatorial → orbital) of an Earth epoch at `state`, `days` after the vernal
/// equinox, with the dissertation's S₀, mean flux distance and albedo model (geometry in f64). Not inlined, so that
/// its frame (the core builds the ≈ 6 KB context by value) is released before a solver runs.
#[inline(never)]
pub fn dissertation_context(
    state: &OrbitState,
    days: f64,
) -> Result<(CompactEpochContext<f32>, Matrix3<f64>), DemoError> {
    let planet = Planet::Earth;
    let sun = SunModel::Equinox {
        days_since_vernal_equinox: days,
    }
    .geometry(planet)?;
    let g = EpochGeometry::new(
        planet,
        state,
        &sun,
        SOLAR_CONSTANT_DISSERTATION_W_M2,
        FluxDistance::Mean,
    )?;
    let env = FluxEnvironment::for_planet(&g.planet_constants, g.solar_flux_w_m2)
        .with_albedo_model(AlbedoModel::Dissertation);
    let ctx = CompactEpochContext::<f32>::new(&env, &g.b_matrix, &g.sun_eq, g.radius_m)?;
    Ok((ctx, g.b_matrix))
}

/// One attitude estimate of the pipeline (or why there is none at that time).
#[derive(Debug, Clone, Copy)]
pub struct EstimateEvent {
    /// Round after which the estimate ran.
    pub round: usize,
    /// The estimate time (s, pass time): the aligned time of the channels.
    pub t_s: f64,
    /// The estimate.
    pub result: Result<Estimate<f32>, EstimatorError>,
    /// Instructions the estimate took (from the application's counter; 0 on the host).
    pub instructions: u64,
}

impl EstimateEvent {
    /// Storage for an event before the first estimate (round 0, no estimate yet).
    pub const EMPTY: Self = Self {
        round: 0,
        t_s: 0.0,
        result: Err(EstimatorError::NoEstimates),
        instructions: 0,
    };
}

/// What [`run_estimator`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EstimatorSummary {
    /// Acquisition rounds.
    pub rounds: u64,
    /// Rounds missed by the schedule.
    pub missed: u64,
    /// Samples delivered to the estimator.
    pub samples: u32,
    /// Channel reads that produced no sample.
    pub channel_errors: u32,
    /// Samples the estimator's inverse solvers rejected (or could not route).
    pub rejected: u32,
    /// Estimates attempted.
    pub estimates: u32,
    /// Estimates that returned an error (the first ones are the inverse solvers' warm-up).
    pub failed: u32,
}

/// The acquisition layer's sink in the real pipeline: the end-to-end estimator. Sample times are shifted onto
/// pass time (the window starts at [`Trace::CASE2_WINDOW_START_S`]).
#[derive(Debug)]
pub struct EstimatorSink<'a, 'b> {
    /// The estimator.
    pub estimator: &'a mut FwEstimator<'b>,
    /// Estimator time of acquisition time 0 (s).
    pub t0_s: f64,
    /// Samples delivered.
    pub samples: u32,
    /// Samples rejected.
    pub rejected: u32,
}

impl TemperatureSink for EstimatorSink<'_, '_> {
    fn accept(&mut self, s: &ChannelSample) {
        self.samples += 1;
        let flags = self
            .estimator
            .push(s.channel, Sample::new(self.t0_s + s.t_s(), s.temperature_k));
        if flags.is_err() || flags.is_ok_and(|f| f.contains(thermatt::ihcp::Flags::REJECTED)) {
            self.rejected += 1;
        }
    }
}

/// Runs the real pipeline on the case-2 window: emulated MAX31856 chips → driver → acquisition → `est`, with an
/// estimate every [`ESTIMATE_EVERY_ROUNDS`] rounds at the channels' aligned time, reported to `report`.
/// `counter` is the application's instruction (or cycle) counter, read around each estimate. Each estimate is
/// written into `event` (the application's storage: an estimate is ≈ 0.8 KB, which a microcontroller keeps in
/// static RAM rather than on its stack) before it is reported.
#[inline(never)]
pub fn run_estimator(
    est: &mut FwEstimator<'_>,
    event: &mut EstimateEvent,
    counter: &mut dyn FnMut() -> u64,
    report: &mut dyn FnMut(&EstimateEvent),
) -> Result<EstimatorSummary, DemoError> {
    let clock = SimClock::new();
    // Used in place, not moved out of the result (one 0.5 KB copy less on the stack during the estimates).
    let mut built = case2_front_ends(&clock);
    let front_ends = match &mut built {
        Ok(f) => f,
        Err(e) => return Err(*e),
    };
    let mut sink = EstimatorSink {
        estimator: est,
        t0_s: f64::from(Trace::CASE2_WINDOW_START_S),
        samples: 0,
        rejected: 0,
    };
    let mut summary = EstimatorSummary::default();
    let mut acq = Acquisition::<CHANNELS>::new(Trace::CASE2_WINDOW_DT_US);
    let mut delay = SimDelay(&clock);
    let mut clk = &clock;
    for k in 0..WINDOW_ROUNDS {
        summary.channel_errors += poll(&mut acq, front_ends, &mut clk, &mut delay, &mut sink);
        if k % ESTIMATE_EVERY_ROUNDS == 0 && k > 0 {
            if let Some(t) = sink.estimator.aligned_time() {
                summary.estimates += 1;
                summary.failed += u32::from(!estimate_at(sink.estimator, event, k, t, counter, report));
            }
        }
        let next = acq.next_due_us().unwrap_or(0);
        clock.advance_us(next.saturating_sub(clock.get_us()));
    }
    summary.rounds = acq.rounds();
    summary.missed = acq.missed_rounds();
    summary.samples = sink.samples;
    summary.rejected = sink.rejected;
    Ok(summary)
}

/// Replays the case-2 window through the real front end (emulated MAX31856 chips → driver → acquisition, 1 s
/// rounds) into `sink`, calling `after_round(sink, k)` after round `k`; returns the rounds run. The sample times
/// are acquisition time: add [`Trace::CASE2_WINDOW_START_S`] for pass time. The estimator-agnostic form of
/// [`run_estimator`]'s loop (the fault-injection harness drives its own estimator and checkpoints with it).
pub fn replay_case2<S: TemperatureSink>(
    sink: &mut S,
    after_round: &mut dyn FnMut(&mut S, usize),
) -> Result<u64, DemoError> {
    let clock = SimClock::new();
    let mut front_ends = case2_front_ends(&clock)?;
    let mut acq = Acquisition::<CHANNELS>::new(Trace::CASE2_WINDOW_DT_US);
    let mut delay = SimDelay(&clock);
    let mut clk = &clock;
    for k in 0..WINDOW_ROUNDS {
        poll(&mut acq, &mut front_ends, &mut clk, &mut delay, sink);
        after_round(sink, k);
        let next = acq.next_due_us().unwrap_or(0);
        clock.advance_us(next.saturating_sub(clock.get_us()));
    }
    Ok(acq.rounds())
}

/// The six emulated MAX31856 chips of the case-2 window, configured (type K, no averaging, 50 Hz, open-circuit
/// detection) and in continuous mode. Not inlined, so that the construction's temporaries leave the stack.
#[inline(never)]
fn case2_front_ends(
    clock: &SimClock,
) -> Result<[Max31856<EmulatedMax31856<'_>, max31856::Continuous>; CHANNELS], DemoError> {
    let config = Config {
        thermocouple: TcType::K,
        averaging: Averaging::One,
        filter: MainsFilter::Hz50,
        open_circuit: OpenCircuitDetection::Enabled,
    };
    let mut devices = heapless::Vec::<_, CHANNELS>::new();
    for c in 0..CHANNELS {
        let trace = Trace::case2_window(c).ok_or(DemoError::Channels)?;
        let mut dev = Max31856::new(EmulatedMax31856::new(clock, trace, 0, COLD_JUNCTION_C));
        dev.configure(config)?;
        let dev = dev.into_continuous().map_err(|e| e.error)?;
        if devices.push(dev).is_err() {
            break;
        }
    }
    devices.into_array::<CHANNELS>().map_err(|_| DemoError::Channels)
}

/// One acquisition round (if due) into the estimator; returns the channel reads that failed. Not inlined, so
/// that the drivers' and the inverse solvers' stack frames are never live at the same time as the estimate's.
#[inline(never)]
fn poll<F: ThermocoupleFrontEnd, C: MonotonicClock, D: DelayNs, S: TemperatureSink>(
    acq: &mut Acquisition<CHANNELS>,
    front_ends: &mut [F; CHANNELS],
    clock: &mut C,
    delay: &mut D,
    sink: &mut S,
) -> u32 {
    acq.poll(front_ends, clock, delay, sink)
        .map_or(0, |round| round.results.iter().filter(|r| r.is_err()).count() as u32)
}

/// One estimate at `t_s` into `event`, with the instructions it took by `counter`, reported to `report`;
/// whether it succeeded. Not inlined (see [`poll`]).
#[inline(never)]
fn estimate_at(
    est: &mut FwEstimator<'_>,
    event: &mut EstimateEvent,
    round: usize,
    t_s: f64,
    counter: &mut dyn FnMut() -> u64,
    report: &mut dyn FnMut(&EstimateEvent),
) -> bool {
    event.round = round;
    event.t_s = t_s;
    let c0 = counter();
    est.estimate_into(t_s, &mut event.result);
    event.instructions = counter().saturating_sub(c0);
    report(event);
    event.result.is_ok()
}

/// Writes the line the QEMU run prints for an estimate: round; time (ms), angles (millidegrees) and cost
/// (mW²/m⁴) rounded for reading; channels used, shadow, which angles were determined, warm/cold, ambiguity,
/// evaluations; the verdict (issue 12: confident or the doubt, and the Cramér–Rao 1σ of each determined angle in
/// millidegrees, `-` when not determined or there is no bound); then every float exactly, as its IEEE-754 bits
/// in hex (`bits=t,pitch,yaw,roll,cost,age`), so that the host comparison is bit for bit. Or the error. Integers
/// and hex only: the firmware links no float formatting.
pub fn write_estimate_line<W: fmt::Write>(w: &mut W, e: &EstimateEvent) -> fmt::Result {
    write!(w, "estimate round={} t_ms={}", e.round, round_i64(e.t_s * 1e3))?;
    match &e.result {
        Ok(x) => {
            let [p, y, r] = x.attitude.to_degrees();
            let det = |b: bool| if b { '1' } else { '0' };
            write!(
                w,
                " pitch_mdeg={} yaw_mdeg={} roll_mdeg={} cost_milli={} used={} shadow={} determined={}{}{} start={} \
                 ambiguous={} evals={}",
                round_i64(f64::from(p) * 1e3),
                round_i64(f64::from(y) * 1e3),
                round_i64(f64::from(r) * 1e3),
                round_i64(f64::from(x.cost) * 1e3),
                x.used.0,
                u8::from(x.in_shadow),
                det(x.determined[0]),
                det(x.determined[1]),
                det(x.determined[2]),
                match x.start {
                    StartKind::Warm => "warm",
                    StartKind::Cold => "cold",
                },
                u8::from(x.ambiguous),
                x.evaluations,
            )?;
            write_verdict(w, x)?;
            write!(
                w,
                " bits={:016x},{:08x},{:08x},{:08x},{:08x},{:016x}",
                e.t_s.to_bits(),
                x.attitude.pitch.to_bits(),
                x.attitude.yaw.to_bits(),
                x.attitude.roll.to_bits(),
                x.cost.to_bits(),
                x.data_age_s.to_bits()
            )
        }
        Err(EstimatorError::NotEnoughSensors { usable, .. }) => write!(w, " error=not-enough-sensors usable={usable}"),
        Err(EstimatorError::NoEstimates) => w.write_str(" error=no-estimates"),
        Err(_) => w.write_str(" error=other"),
    }
}

/// The verdict fields of an estimate line: `confident=1`, or `confident=0 doubt=…`; then `sigma_mdeg=ϑ,ψ,γ`.
fn write_verdict<W: fmt::Write>(w: &mut W, x: &Estimate<f32>) -> fmt::Result {
    let v = &x.verdict;
    write!(w, " confident={}", u8::from(v.confident))?;
    if !v.confident {
        write!(w, " doubt={}", v.doubt.name())?;
    }
    w.write_str(" sigma_mdeg=")?;
    for (k, s) in (0..3)
        .map(|k| x.bound.as_ref().and_then(|b| b.sigma_rad.get(k).copied().flatten()))
        .enumerate()
    {
        if k > 0 {
            w.write_char(',')?;
        }
        match s {
            Some(s) => write!(w, "{}", round_i64(f64::from(s).to_degrees() * 1e3))?,
            None => w.write_char('-')?,
        }
    }
    Ok(())
}

/// `x` rounded to the nearest integer (half away from zero), saturating; 0 for NaN. For readable integer fields.
fn round_i64(x: f64) -> i64 {
    // `as` saturates and maps NaN to 0.
    if x >= 0.0 {
        (x + 0.5) as i64
    } else {
        (x - 0.5) as i64
    }
}

/// A dissertation reference case (SPEC §7) as published: orbit, date, true attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaseSpec {
    /// The case number, e.g. "1.1".
    pub name: &'static str,
    /// Perigee and apogee altitude (km).
    pub altitudes_km: [f64; 2],
    /// Ω, i, ω, u (deg).
    pub angles_deg: [f64; 4],
    /// Days since the vernal equinox.
    pub days: f64,
    /// True (ϑ, ψ, γ) (deg).
    pub truth_deg: [f32; 3],
}

/// Cases 1.1 (circular, diffuse albedo), 2.1 (elliptic, lit before shadow) and 3.1 (perigee, 150 days).
pub const CASES: [CaseSpec; 3] = [
    CaseSpec {
        name: "1.1",
        altitudes_km: [500.0, 500.0],
        angles_deg: [30.0, 20.0, 0.0, 0.0],
        days: 0.0,
        truth_deg: [20.0, 70.0, 10.0],
    },
    CaseSpec {
        name: "2.1",
        altitudes_km: [400.0, 600.0],
        angles_deg: [40.0, 50.0, 60.0, 81.0],
        days: 0.0,
        truth_deg: [50.0, 50.0, 50.0],
    },
    CaseSpec {
        name: "3.1",
        altitudes_km: [350.0, 850.0],
        angles_deg: [0.0, 70.0, 90.0, 90.0],
        days: 150.0,
        truth_deg: [45.5, -63.0, 7.0],
    },
];

/// A case ready to solve in f32: the compact epoch context (dissertation albedo model, no quadrature table, so a few
/// hundred bytes), the six CubeSat plates, the fluxes at the true attitude.
#[derive(Debug, Clone)]
pub struct SolveCase {
    /// The published case.
    pub spec: CaseSpec,
    /// Flux models' epoch context.
    pub ctx: CompactEpochContext<f32>,
    /// The plates (SPEC §7).
    pub plates: [Plate<f32>; 6],
    /// Absorbed fluxes at the truth (W/m²).
    pub measured_w_m2: [f32; 6],
    /// The true attitude.
    pub truth: Attitude<f32>,
}

impl SolveCase {
    /// Builds the case into `slot` (static storage on a target, so that the ≈ 6 KB context is not returned
    /// through the stack more than once).
    pub fn build_into(spec: CaseSpec, slot: &mut Option<SolveCase>) -> Result<(), DemoError> {
        *slot = None;
        let case = slot.insert(SolveCase {
            spec,
            ctx: Self::context(&spec)?,
            plates: cubesat6::<f32>(),
            measured_w_m2: [0.0; 6],
            truth: {
                let [p, y, r] = spec.truth_deg;
                Attitude::from_degrees(p, y, r)?
            },
        });
        let mut samples = [FluxSample::<f32>::default(); 6];
        absorbed(&case.ctx, &case.plates, &case.truth, &mut samples)?;
        case.measured_w_m2 = samples.map(|s| s.absorbed_w_m2);
        Ok(())
    }

    /// The epoch context of a case: geometry in f64, flux context in f32. Not inlined, so that its frame (the
    /// core builds the ≈ 6 KB context by value) is released before the solver runs.
    #[inline(never)]
    fn context(spec: &CaseSpec) -> Result<CompactEpochContext<f32>, DemoError> {
        let planet = Planet::Earth;
        let constants = planet.constants();
        let [hp, ha] = spec.altitudes_km;
        let [raan, inc, argp, u] = spec.angles_deg;
        let orbit = KeplerOrbit::new(OrbitElements::from_km_deg(hp, ha, raan, inc, argp), &constants)?
            .state_at_arg_latitude(u.to_radians())?;
        Ok(dissertation_context(&orbit, spec.days)?.0)
    }

    /// Builds the case by value (host use).
    pub fn new(spec: CaseSpec) -> Result<Self, DemoError> {
        let ctx = Self::context(&spec)?;
        let plates = cubesat6::<f32>();
        let [p, y, r] = spec.truth_deg;
        let truth = Attitude::from_degrees(p, y, r)?;
        let mut samples = [FluxSample::<f32>::default(); 6];
        absorbed(&ctx, &plates, &truth, &mut samples)?;
        let measured_w_m2 = samples.map(|s| s.absorbed_w_m2);
        Ok(SolveCase {
            spec,
            ctx,
            plates,
            measured_w_m2,
            truth,
        })
    }

    /// Cold determination: `restarts` seeded random starts (the dissertation uses 1000), default settings.
    pub fn solve_cold(&self, restarts: usize, seed: u64) -> Result<Solution<f32>, DemoError> {
        let model = PlateModel::new(&self.ctx, &self.plates);
        let problem = Problem::new(&model, &self.measured_w_m2)?;
        let config = RestartConfig::<f32> {
            restarts,
            ..RestartConfig::default()
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        Ok(solve_faithful(&problem, &config, &[], &mut rng)?)
    }

    /// Warm determination: one descent from `start` (e.g. the previous estimate), no random restarts.
    pub fn solve_warm(&self, start: &Attitude<f32>) -> Result<Solution<f32>, DemoError> {
        let model = PlateModel::new(&self.ctx, &self.plates);
        let problem = Problem::new(&model, &self.measured_w_m2)?;
        let config = RestartConfig::<f32> {
            restarts: 0,
            ..RestartConfig::default()
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        Ok(solve_faithful(
            &problem,
            &config,
            core::slice::from_ref(start),
            &mut rng,
        )?)
    }

    /// A warm start: the truth moved by (+2°, −2°, +2°), as after a few seconds of unmodelled motion.
    pub fn warm_start(&self) -> Result<Attitude<f32>, DemoError> {
        let [p, y, r] = self.spec.truth_deg;
        Ok(Attitude::from_degrees(p + 2.0, y - 2.0, r + 2.0)?)
    }
}

/// Writes the line the QEMU run prints for a flux estimate (`{}` of f32/f64 is the shortest round-trip form, so
/// the host parses back the exact values).
pub fn write_ihcp_line<W: fmt::Write>(w: &mut W, e: &IhcpEvent) -> fmt::Result {
    write!(
        w,
        "ihcp ch={} t={} q={} s={} f={}",
        e.channel, e.t_s, e.flux_w_m2, e.sigma_w_m2, e.flags
    )
}

/// Writes the line the QEMU run prints for an attitude solution; `mode` is `cold` or `warm`.
pub fn write_solve_line<W: fmt::Write>(w: &mut W, case: &SolveCase, mode: &str, s: &Solution<f32>) -> fmt::Result {
    let [p, y, r] = s.attitude.to_degrees();
    let err_deg = s.attitude.rotation_angle_to(&case.truth).to_degrees();
    write!(
        w,
        "solve case={} mode={} pitch={} yaw={} roll={} cost={} err_deg={} restarts={} iters={} evals={}",
        case.spec.name, mode, p, y, r, s.cost, err_deg, s.restarts, s.iterations, s.evaluations
    )
}
