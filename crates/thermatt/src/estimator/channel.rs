//! One sensor channel: the plate (geometry + coating), its online inverse solver, a short history of flux
//! estimates for time alignment, and its health state.

use super::{EstimatorError, Exclusion, HealthConfig};
use crate::flux::Plate;
use crate::ihcp::{BeckConfig, Flags, FluxEstimate, PlateEstimator, Sample};
use crate::sensor::SensorSpec;
use nalgebra::{convert, RealField, Vector3};

/// Flux estimates kept per channel for alignment (at 1 Hz, 16 s of history).
pub const HISTORY: usize = 16;

/// The health of one channel as of its last sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelHealth {
    /// The latest fault and the time (s) of the last sample that showed it; cleared after recovery.
    pub fault: Option<(Exclusion, f64)>,
    /// Good samples since the last faulty one.
    pub good_since_fault: usize,
    /// Time of the last accepted sample (s).
    pub last_accepted_t_s: Option<f64>,
    /// Consecutive samples with a bit-identical reading (stuck detector).
    pub repeats: usize,
    /// Flags of the last sample.
    pub last_flags: Flags,
    /// Samples pushed, accepted and rejected over the channel's life.
    pub samples: usize,
    /// Rejected samples over the channel's life.
    pub rejected: usize,
    /// Time of the sample that (re)initialised the inverse solver (s).
    pub initialised_t_s: Option<f64>,
}

/// One channel.
#[derive(Debug, Clone, Copy)]
pub struct Channel<T> {
    spec: SensorSpec,
    plate: Plate<T>,
    ihcp: PlateEstimator<T>,
    history: [Option<FluxEstimate<T>>; HISTORY],
    /// Index of the next slot to write in `history`.
    head: usize,
    last_reading: Option<T>,
    health: ChannelHealth,
}

/// What the alignment of one channel to a time gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Aligned<T> {
    /// Interpolated flux (W/m²) and σ (W/m²).
    Flux(T, T),
    /// No usable estimate: the reason.
    Excluded(Exclusion),
}

impl<T: RealField + Copy> Channel<T> {
    /// A channel for the plate `spec` with body-frame normal `normal_body` (any non-zero length); `beck` sets the
    /// inverse solver (sampling interval, noise, quantum, future steps r, plausibility limits).
    pub fn new(spec: &SensorSpec, normal_body: Vector3<T>, beck: BeckConfig) -> Result<Self, EstimatorError> {
        let plate = Plate::new(
            normal_body,
            convert(spec.coating.solar_absorptance),
            convert(spec.coating.emissivity),
        )
        .map_err(EstimatorError::Flux)?;
        let ihcp = PlateEstimator::new(spec, beck).map_err(EstimatorError::Ihcp)?;
        Ok(Channel {
            spec: *spec,
            plate,
            ihcp,
            history: [None; HISTORY],
            head: 0,
            last_reading: None,
            health: ChannelHealth {
                fault: None,
                good_since_fault: 0,
                last_accepted_t_s: None,
                repeats: 0,
                last_flags: Flags::NONE,
                samples: 0,
                rejected: 0,
                initialised_t_s: None,
            },
        })
    }

    /// The sensor plate spec.
    pub fn spec(&self) -> &SensorSpec {
        &self.spec
    }

    /// The flux-model plate (normal and coating).
    pub fn plate(&self) -> &Plate<T> {
        &self.plate
    }

    /// The inverse solver's latency (s) between an estimate's time and the sample that releases it.
    pub fn latency_s(&self) -> f64 {
        self.ihcp.latency_s()
    }

    /// The health state.
    pub fn health(&self) -> &ChannelHealth {
        &self.health
    }

    /// The newest flux estimate.
    pub fn latest(&self) -> Option<&FluxEstimate<T>> {
        let i = (self.head + HISTORY - 1) % HISTORY;
        self.history.get(i).and_then(Option::as_ref)
    }

    fn set_fault(&mut self, reason: Exclusion, t_s: f64) {
        self.health.fault = Some((reason, t_s));
        self.health.good_since_fault = 0;
    }

    fn clear_history(&mut self) {
        self.history = [None; HISTORY];
        self.head = 0;
    }

    /// Feeds one sample and updates the health state; returns the inverse solver's flags.
    pub fn push(&mut self, sample: Sample<T>, cfg: &HealthConfig) -> Flags {
        self.health.samples += 1;
        let out = self.ihcp.push(sample);
        let flags = out.flags;
        self.health.last_flags = flags;
        // A rejected sample's time may be NaN; fault times must stay finite for the hold-off test.
        let t_fault = if sample.t_s.is_finite() {
            sample.t_s
        } else {
            self.health.last_accepted_t_s.unwrap_or(0.0)
        };
        if flags.contains(Flags::RESET) {
            self.clear_history();
            self.health.initialised_t_s = None;
        }
        if flags.contains(Flags::REJECTED) {
            self.health.rejected += 1;
            self.set_fault(Exclusion::from_flags(flags), t_fault);
            return flags;
        }
        self.health.last_accepted_t_s = Some(sample.t_s);
        if self.health.initialised_t_s.is_none() {
            self.health.initialised_t_s = Some(sample.t_s);
        }
        // Stuck detector: a bit-identical reading repeated `stuck_samples` times. With σ_T ≥ a few quanta such
        // runs do not happen by chance (see HealthConfig::stuck_samples).
        if self.last_reading == Some(sample.temp_k) {
            self.health.repeats += 1;
        } else {
            self.health.repeats = 0;
        }
        self.last_reading = Some(sample.temp_k);
        if cfg.stuck_samples > 0 && self.health.repeats + 1 >= cfg.stuck_samples {
            self.set_fault(Exclusion::Stuck, sample.t_s);
        } else {
            self.health.good_since_fault = self.health.good_since_fault.saturating_add(1);
        }
        if let Some(e) = out.estimate {
            if e.flags.contains(Flags::FLUX_IMPLAUSIBLE) || !e.absorbed_flux_w_m2.is_finite() {
                self.set_fault(Exclusion::FluxImplausible, sample.t_s);
            }
            if let Some(slot) = self.history.get_mut(self.head) {
                *slot = Some(e);
            }
            self.head = (self.head + 1) % HISTORY;
        }
        flags
    }

    /// Whether the channel is still under a fault at estimate time `t_s`: the fault clears once
    /// `recovery_samples` good samples have arrived and every estimate around `t_s` was made from samples after
    /// the fault (t_s > t_fault + latency).
    /// The fault that holds at `t_s`, if any: a fault holds until enough good samples arrived and `t_s` is past
    /// the inverse solver's latency after it.
    fn active_fault(&self, t_s: f64, cfg: &HealthConfig) -> Option<Exclusion> {
        let (reason, t_fault) = self.health.fault?;
        let recovered = self.health.good_since_fault >= cfg.recovery_samples && t_s > t_fault + self.latency_s();
        (!recovered).then_some(reason)
    }

    /// Clears a fault that no longer holds at `t_s` (the estimator does this before aligning).
    /// Returns whether it cleared one.
    pub(crate) fn expire_fault(&mut self, t_s: f64, cfg: &HealthConfig) -> bool {
        if self.health.fault.is_some() && self.active_fault(t_s, cfg).is_none() {
            self.health.fault = None;
            return true;
        }
        false
    }

    /// Starts the channel afresh: inverse solver, history, last reading and health (its lifetime counters are
    /// kept). Used to recover from corrupted state.
    pub(crate) fn reset(&mut self) {
        self.ihcp.reset();
        self.clear_history();
        self.last_reading = None;
        self.health = ChannelHealth {
            fault: None,
            good_since_fault: 0,
            last_accepted_t_s: None,
            repeats: 0,
            last_flags: Flags::NONE,
            samples: self.health.samples,
            rejected: self.health.rejected,
            initialised_t_s: None,
        };
    }

    /// The channel's flux at `t_s` (linear between the two estimates that bracket it), or why it cannot give one.
    /// `newest_sample_t_s` is the estimator's reference time (for the stale test).
    pub(crate) fn align(&mut self, t_s: f64, newest_sample_t_s: f64, cfg: &HealthConfig) -> Aligned<T> {
        let Some(last) = self.health.last_accepted_t_s else {
            return Aligned::Excluded(Exclusion::NoData);
        };
        if let Some(reason) = self.active_fault(t_s, cfg) {
            return Aligned::Excluded(reason);
        }
        if newest_sample_t_s - last > cfg.stale_after_s {
            return Aligned::Excluded(Exclusion::Stale);
        }
        match self.health.initialised_t_s {
            Some(t0) if t_s >= t0 + cfg.warmup_s => {}
            _ => return Aligned::Excluded(Exclusion::Warmup),
        }
        // Walk the history from newest to oldest looking for the bracketing pair.
        let mut newer: Option<FluxEstimate<T>> = None;
        for k in 1..=HISTORY {
            let i = (self.head + HISTORY - k) % HISTORY;
            let Some(Some(e)) = self.history.get(i).copied() else {
                break;
            };
            let te = e.t_s();
            if te <= t_s {
                return match newer {
                    // Exactly at or just after the newest estimate: allow a small extrapolation hold.
                    None if t_s - te <= cfg.max_hold_s => Aligned::Flux(e.absorbed_flux_w_m2, e.sigma_w_m2),
                    None => Aligned::Excluded(Exclusion::NotYetEstimated),
                    Some(n) => {
                        let tn = n.t_s();
                        if tn - te > cfg.max_bracket_s {
                            return Aligned::Excluded(Exclusion::Stale);
                        }
                        let w: T = convert(if tn > te { (t_s - te) / (tn - te) } else { 0.0 });
                        let q = e.absorbed_flux_w_m2 + (n.absorbed_flux_w_m2 - e.absorbed_flux_w_m2) * w;
                        let s = e.sigma_w_m2.max(n.sigma_w_m2);
                        Aligned::Flux(q, s)
                    }
                };
            }
            newer = Some(e);
        }
        match newer {
            None => Aligned::Excluded(Exclusion::Warmup),
            Some(_) => Aligned::Excluded(Exclusion::TooOld),
        }
    }

    /// The time of the newest estimate, if the channel has one.
    pub fn newest_estimate_t_s(&self) -> Option<f64> {
        self.latest().map(FluxEstimate::t_s)
    }
}

impl<T: RealField + Copy> Channel<T> {
    /// Visits the words fixed at construction: the sensor spec, the plate and the inverse solver's model.
    pub fn visit_config<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        crate::integrity::Visit::visit(&mut self.spec, v);
        crate::integrity::Visit::visit(&mut self.plate, v);
        self.ihcp.visit_config(v);
    }

    /// Visits the words that change with the samples: the inverse solver's buffers, the flux history and the
    /// health.
    pub fn visit_state<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        use crate::integrity::Visit;
        let Channel {
            spec: _,
            plate: _,
            ihcp,
            history,
            head,
            last_reading,
            health,
        } = self;
        ihcp.visit_state(v);
        history.visit(v);
        head.visit(v);
        match last_reading {
            None => v.tag(0),
            Some(x) => {
                v.tag(1);
                v.real(x);
            }
        }
        health.visit(v);
    }
}
