//! Acquisition: sample N channels on a fixed schedule, timestamp every reading from the application's monotonic
//! microsecond clock, convert to kelvin, and deliver the samples to a [`TemperatureSink`].
//!
//! The sink is the seam to the estimator side: today the QEMU run feeds one `thermatt::ihcp::PlateEstimator` per
//! channel; the end-to-end `Estimator` (issue 6) implements the same trait. Nothing allocates: a round's results
//! are a `heapless::Vec` of capacity N.
//!
//! **Schedule.** Rounds are due at t₀, t₀ + P, t₀ + 2P, … (P = `period_us`, t₀ = the first poll). A round runs
//! when `poll` is called at or after its due time; rounds that were overrun entirely are skipped and counted in
//! [`Acquisition::missed_rounds`], so the schedule never drifts. Each channel is stamped right after its own read
//! returns, so the per-channel conversion latency is in the timestamp, not hidden.

use embedded_hal::delay::DelayNs;
use heapless::Vec;
use thermatt::thermocouple::ThermocoupleError;

use crate::frontend::{Faults, Reading, ThermocoupleFrontEnd};
use crate::ZERO_CELSIUS_K;

/// A monotonic microsecond clock supplied by the application (a hardware timer, RTIC's monotonic, or the
/// simulated clock of the emulator). It must never go backwards.
pub trait MonotonicClock {
    /// Microseconds since an arbitrary origin.
    fn now_us(&mut self) -> u64;
}

impl<C: MonotonicClock + ?Sized> MonotonicClock for &mut C {
    fn now_us(&mut self) -> u64 {
        (**self).now_us()
    }
}

/// One timestamped channel temperature.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ChannelSample {
    /// Channel index (0-based, the order of the front-end array).
    pub channel: usize,
    /// Time stamp (µs, the application's clock), taken when the read returned.
    pub t_us: u64,
    /// Hot-junction (plate) temperature (K).
    pub temperature_k: f32,
    /// Cold-junction temperature (°C).
    pub cold_junction_c: f32,
    /// Faults the front-end reported (a sample with [`Faults::invalidates_reading`] is not delivered).
    pub faults: Faults,
}

impl ChannelSample {
    /// The time stamp in seconds (f64, as `thermatt::ihcp::Sample` takes it).
    pub fn t_s(&self) -> f64 {
        self.t_us as f64 * 1e-6
    }
}

/// Why a channel produced no sample in a round.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ChannelError<E> {
    /// The front-end failed (bus error, protocol).
    FrontEnd(E),
    /// The EMF could not be converted (outside the NIST range).
    Conversion(#[cfg_attr(feature = "defmt", defmt(Debug2Format))] ThermocoupleError),
    /// The front-end flagged the reading invalid (open circuit, over/under-voltage, out of range).
    Fault(Faults),
}

/// Receives the samples of each round, channel by channel, in channel order.
pub trait TemperatureSink {
    /// One valid sample.
    fn accept(&mut self, sample: &ChannelSample);
}

/// The outcome of one round.
#[derive(Debug, Clone, PartialEq)]
pub struct Round<E, const N: usize> {
    /// The time the round was due (µs).
    pub due_us: u64,
    /// Per channel, in channel order: the sample delivered, or why there is none.
    pub results: Vec<Result<ChannelSample, ChannelError<E>>, N>,
}

/// The sampling schedule of N channels.
#[derive(Debug, Clone)]
pub struct Acquisition<const N: usize> {
    period_us: u64,
    next_due_us: Option<u64>,
    rounds: u64,
    missed: u64,
}

impl<const N: usize> Acquisition<N> {
    /// A schedule with one round every `period_us` (at least 1 µs).
    pub fn new(period_us: u64) -> Self {
        Acquisition {
            period_us: period_us.max(1),
            next_due_us: None,
            rounds: 0,
            missed: 0,
        }
    }

    /// The period (µs).
    pub fn period_us(&self) -> u64 {
        self.period_us
    }

    /// Rounds run so far.
    pub fn rounds(&self) -> u64 {
        self.rounds
    }

    /// Rounds skipped because `poll` came more than a period late.
    pub fn missed_rounds(&self) -> u64 {
        self.missed
    }

    /// When the next round is due (µs), once the schedule has started.
    pub fn next_due_us(&self) -> Option<u64> {
        self.next_due_us
    }

    /// Runs a round if one is due: reads every channel, stamps, converts and delivers valid samples to `sink`.
    /// Returns `None` when no round is due yet.
    pub fn poll<F, C, D, S>(
        &mut self,
        front_ends: &mut [F; N],
        clock: &mut C,
        delay: &mut D,
        sink: &mut S,
    ) -> Option<Round<F::Error, N>>
    where
        F: ThermocoupleFrontEnd,
        C: MonotonicClock,
        D: DelayNs,
        S: TemperatureSink,
    {
        let now = clock.now_us();
        let due = *self.next_due_us.get_or_insert(now);
        if now < due {
            return None;
        }
        // Skip the rounds that were overrun entirely; the next one is due strictly after `now`.
        let late = (now - due) / self.period_us;
        self.missed += late;
        self.next_due_us = Some(due + (late + 1) * self.period_us);
        self.rounds += 1;

        let mut results = Vec::new();
        for (channel, fe) in front_ends.iter_mut().enumerate() {
            let r = fe.read(delay);
            let t_us = clock.now_us();
            let result = match r {
                Err(e) => Err(ChannelError::FrontEnd(e)),
                Ok(reading) => sample(channel, t_us, &reading),
            };
            if let Ok(s) = &result {
                sink.accept(s);
            }
            // Capacity N and at most N channels: the push cannot fail.
            let _ = results.push(result);
        }
        Some(Round {
            due_us: due + late * self.period_us,
            results,
        })
    }
}

fn sample<E>(channel: usize, t_us: u64, reading: &Reading) -> Result<ChannelSample, ChannelError<E>> {
    if reading.faults.invalidates_reading() {
        return Err(ChannelError::Fault(reading.faults));
    }
    let hot_c = reading.hot_junction_c().map_err(ChannelError::Conversion)?;
    Ok(ChannelSample {
        channel,
        t_us,
        temperature_k: hot_c + ZERO_CELSIUS_K,
        cold_junction_c: reading.cold_junction_c,
        faults: reading.faults,
    })
}
