//! The fault-injection harness on QEMU's mps2-an386 (Cortex-M4F), issue 11: seeded random single-bit upsets of
//! the f32 pipeline estimator, per protection level, classified against the flip-free run.
//!
//! For each level (`NONE`, `STANDARD`, `FULL` by default) it builds the firmware's estimator
//! (`demo::case2_estimator_in`: the pipeline's configuration, with that protection and owned channel slots so that
//! the estimator can be copied), replays the compiled-in case-2 window through the real front end (emulated
//! MAX31856 ×6 → driver → acquisition, `demo::replay_case2`), and keeps a checkpoint every [`EVERY_ROUNDS`] s
//! after the first successful estimate: a copy of the estimator just before an estimate, with the
//! [`FOLLOW_UP_SAMPLES`] rounds of samples that follow it. Each checkpoint's flip-free outputs are measured once;
//! then each injection copies a checkpoint and runs the core's `thermatt::integrity::injection::run` (the same
//! sites, draws, hooks and classification as the host's `thermatt fault-inject`).
//!
//! Output, one line each: `faults_checkpoint level=… index=… t=… evaluations=… reference=ok|error`, then per level
//! `faults level=… injections=… harmless=… detected=… rejected=… escaped=… crashed=0 checkpoints=… ticks_ns=…`
//! and one `faults_site level=… site=… …` line per site, progress lines `faults_progress level=… done=…` every
//! [`PROGRESS_EVERY`] injections, and `result ok` (exit 0) unless an upset escaped under `FULL` (`result fail`,
//! exit 1). A panic ends the run through the panic handler (`result fail: panic …`, exit 1), so `crashed` is
//! always 0 in a completed run. `ticks_ns` is SysTick time: instructions under `-icount shift=0`, roughly wall
//! time without `-icount`.
//!
//! Build-time settings (environment variables read when the binary is compiled):
//! * `THERMATT_FAULTS_INJECTIONS` — injections per level (default [`DEFAULT_INJECTIONS`], the CI size);
//! * `THERMATT_FAULTS_LEVELS` — comma-separated levels among `none`, `standard`, `full` (default all three);
//! * `THERMATT_FAULTS_SEED` — the seed of the injection stream (default 11);
//! * `THERMATT_FAULTS_FIRST` — the index of the first injection (default 0), to replay part of a campaign.
//!
//! Every escape is also printed, `faults_escape level=… index=… checkpoint=… site=… fraction=… evaluation=…`, so
//! that it can be replayed (on the host: the same draw from `injection_seed(seed, index)`).
#![no_std]
#![no_main]

#[path = "../rt.rs"]
mod rt;

use core::fmt::Write as _;
use core::mem::MaybeUninit;

use cortex_m_rt::entry;
use cortex_m_semihosting::hio;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::estimator::{Estimator, Protection};
use thermatt::ihcp::Sample;
use thermatt::integrity::injection::{self, Draw, Outcome, Reference, Site, Tallies, Tally, FOLLOW_UP_SAMPLES};
use thermatt_firmware::acquisition::{ChannelSample, TemperatureSink};
use thermatt_firmware::demo::{self, ChannelSlots};
use thermatt_firmware::emulator::Trace;

/// The estimator under test: the firmware's, with its six channel slots inside it (≈ 10 KB) so that it can be
/// copied.
type Est = Estimator<f32, Xoshiro256PlusPlus, 0, ChannelSlots>;

/// Injections per level when `THERMATT_FAULTS_INJECTIONS` is not set: the CI size (see `firmware/check.sh`).
const DEFAULT_INJECTIONS: u64 = 1000;
/// Injections per level.
const INJECTIONS: u64 = parse_u64(option_env!("THERMATT_FAULTS_INJECTIONS"), DEFAULT_INJECTIONS);
/// The seed of the injection stream.
const SEED: u64 = parse_u64(option_env!("THERMATT_FAULTS_SEED"), 11);
/// The index of the first injection (to replay part of a campaign: injection `i` depends only on the seed and `i`).
const FIRST: u64 = parse_u64(option_env!("THERMATT_FAULTS_FIRST"), 0);
/// The levels to run.
const LEVELS: &str = match option_env!("THERMATT_FAULTS_LEVELS") {
    Some(s) => s,
    None => "none,standard,full",
};
/// Checkpoints per level: at one per [`EVERY_ROUNDS`] from the first warm estimate (60.5 s), 60.5 … 1410.5 s, 14
/// sunlit and 2 in shadow (entry at 1300 s).
const CHECKPOINTS: usize = 16;
/// Rounds (seconds) between checkpoints.
const EVERY_ROUNDS: usize = 90;
/// Follow-up samples kept per checkpoint.
const FOLLOW: usize = FOLLOW_UP_SAMPLES * demo::CHANNELS;
/// A progress line every this many injections.
const PROGRESS_EVERY: u64 = 1000;

/// A decimal `u64` from a build-time variable (a malformed value fails the build).
const fn parse_u64(s: Option<&str>, default: u64) -> u64 {
    let Some(s) = s else { return default };
    let b = s.as_bytes();
    assert!(!b.is_empty(), "empty number in a THERMATT_FAULTS_* variable");
    let mut n = 0u64;
    let mut i = 0;
    while i < b.len() {
        let d = b[i];
        assert!(
            d.is_ascii_digit(),
            "not a decimal number in a THERMATT_FAULTS_* variable"
        );
        n = n * 10 + (d - b'0') as u64;
        i += 1;
    }
    n
}

/// An estimator just before an estimate, what follows it and its flip-free outputs.
struct Checkpoint {
    est: Est,
    t_s: f64,
    follow: [(usize, Sample<f32>); FOLLOW],
    len: usize,
    reference: Reference<f32>,
}

impl Checkpoint {
    fn follow(&self) -> &[(usize, Sample<f32>)] {
        self.follow.get(..self.len).unwrap_or(&[])
    }
}

/// Static storage (in .bss): the checkpoints (≈ 12 KB each), the estimator the pass runs on and the working copy
/// an injection corrupts.
static mut CHECKPOINT_SLOTS: [MaybeUninit<Checkpoint>; CHECKPOINTS] = [const { MaybeUninit::uninit() }; CHECKPOINTS];
static mut PASS: MaybeUninit<Est> = MaybeUninit::uninit();
static mut WORK: MaybeUninit<Est> = MaybeUninit::uninit();

/// The acquisition sink of the checkpoint run: feeds the estimator and records the follow-up samples of the
/// newest checkpoint.
struct Recorder<'a> {
    est: &'a mut Est,
    cps: &'a mut [MaybeUninit<Checkpoint>; CHECKPOINTS],
    taken: usize,
    recording_since: Option<usize>,
    warm: bool,
    last: Option<usize>,
    failed: Option<thermatt::estimator::EstimatorError>,
}

impl TemperatureSink for Recorder<'_> {
    fn accept(&mut self, s: &ChannelSample) {
        let sample = Sample::new(f64::from(Trace::CASE2_WINDOW_START_S) + s.t_s(), s.temperature_k);
        if let Err(e) = self.est.push(s.channel, sample) {
            self.failed = Some(e);
        }
        if self.recording_since.is_some() {
            if let Some(cp) = self.taken.checked_sub(1).and_then(|i| self.cps.get_mut(i)) {
                // SAFETY: checkpoints below `taken` were written before recording started.
                let cp = unsafe { cp.assume_init_mut() };
                if let Some(slot) = cp.follow.get_mut(cp.len) {
                    *slot = (s.channel, sample);
                    cp.len += 1;
                }
            }
        }
    }
}

impl Recorder<'_> {
    /// After round `k`: end the follow-up recording, take a checkpoint if one is due, estimate as the pipeline
    /// does (every 10 rounds at the aligned time).
    fn after_round(&mut self, k: usize) {
        if self.recording_since.is_some_and(|r| k >= r + FOLLOW_UP_SAMPLES) {
            self.recording_since = None;
        }
        if k % demo::ESTIMATE_EVERY_ROUNDS != 0 || k == 0 {
            return;
        }
        let Some(ta) = self.est.aligned_time() else { return };
        let due = self.warm && self.last.is_none_or(|c| k >= c + EVERY_ROUNDS);
        if due && self.recording_since.is_none() {
            if let Some(slot) = self.cps.get_mut(self.taken) {
                slot.write(Checkpoint {
                    est: self.est.clone(),
                    t_s: ta,
                    follow: [(0, Sample::new(0.0, 0.0)); FOLLOW],
                    len: 0,
                    reference: Reference {
                        first: Err(thermatt::estimator::EstimatorError::NoEstimates),
                        second: Err(thermatt::estimator::EstimatorError::NoEstimates),
                        evaluations: 1,
                    },
                });
                self.taken += 1;
                self.recording_since = Some(k);
                self.last = Some(k);
            }
        }
        if self.est.estimate(ta).is_ok() {
            self.warm = true;
        }
    }
}

#[entry]
fn main() -> ! {
    let mut out = rt::start();
    // SAFETY: the only references to these statics, taken once here (no interrupt handler touches them).
    let (cps, pass, work) = unsafe {
        (
            &mut *core::ptr::addr_of_mut!(CHECKPOINT_SLOTS),
            &mut *core::ptr::addr_of_mut!(PASS),
            &mut *core::ptr::addr_of_mut!(WORK),
        )
    };
    let mut escaped_under_full = 0usize;
    for name in LEVELS.split(',') {
        let protection = match name.trim() {
            "none" => Protection::NONE,
            "standard" => Protection::STANDARD,
            "full" => Protection::FULL,
            other => rt::fail(&mut out, &other),
        };
        let t = level(&mut out, name.trim(), protection, cps, pass, work);
        if protection == Protection::FULL {
            escaped_under_full += t.escaped;
        }
    }
    if escaped_under_full > 0 {
        rt::fail(&mut out, &"an upset escaped under FULL protection");
    }
    rt::pass(&mut out)
}

/// One protection level: checkpoints, references, injections, summary lines.
#[inline(never)]
fn level(
    out: &mut hio::HostStream,
    name: &str,
    protection: Protection,
    cps: &mut [MaybeUninit<Checkpoint>; CHECKPOINTS],
    pass: &mut MaybeUninit<Est>,
    work: &mut MaybeUninit<Est>,
) -> Tally {
    let mut cfg = demo::case2_config();
    cfg.protection = protection;
    let est = match demo::case2_estimator_in([None; demo::CHANNELS], cfg) {
        Ok(e) => pass.write(e),
        Err(e) => rt::fail(out, &e),
    };
    let mut rec = Recorder {
        est,
        cps,
        taken: 0,
        recording_since: None,
        warm: false,
        last: None,
        failed: None,
    };
    if let Err(e) = demo::replay_case2(&mut rec, &mut |r, k| r.after_round(k)) {
        rt::fail(out, &e);
    }
    if let Some(e) = rec.failed {
        rt::fail(out, &e);
    }
    let taken = rec.taken;
    let cps = rec.cps;
    if taken == 0 {
        rt::fail(out, &"no checkpoint in the window");
    }
    // The reference outputs, on a copy of each checkpoint.
    let work = work.write(match cps.first() {
        // SAFETY: checkpoint 0 was written (taken > 0).
        Some(cp) => unsafe { cp.assume_init_ref() }.est.clone(),
        None => rt::fail(out, &"no checkpoint in the window"),
    });
    for (i, slot) in cps.iter_mut().take(taken).enumerate() {
        // SAFETY: the first `taken` checkpoints were written.
        let cp = unsafe { slot.assume_init_mut() };
        work.clone_from(&cp.est);
        cp.reference = Reference::measure(work, cp.t_s, cp.follow());
        let mut l = rt::Line::new();
        let _ = write!(
            l,
            "faults_checkpoint level={name} index={i} t={} follow={} evaluations={} reference={}",
            cp.t_s,
            cp.len,
            cp.reference.evaluations,
            if cp.reference.first.is_ok() && cp.reference.second.is_ok() {
                "ok"
            } else {
                "error"
            }
        );
        l.emit(out);
    }
    // SAFETY: the first `taken` checkpoints were written; no other reference to them is live.
    let cps: &[Checkpoint] = unsafe { core::slice::from_raw_parts(cps.as_ptr().cast::<Checkpoint>(), taken) };
    let mut tallies = Tallies::default();
    let t0 = rt::ticks();
    for i in FIRST..FIRST.saturating_add(INJECTIONS) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(injection::injection_seed(SEED, i));
        let draw = Draw::new(&mut rng, protection, cps.len(), |c| {
            cps.get(c).map_or(1, |cp| cp.reference.evaluations)
        });
        let Some(cp) = cps.get(draw.checkpoint) else {
            rt::fail(out, &"checkpoint out of range");
        };
        work.clone_from(&cp.est);
        let outcome = injection::run(work, cp.t_s, cp.follow(), &cp.reference, &draw);
        tallies.add(draw.site, outcome);
        if outcome == Outcome::Escaped {
            let mut l = rt::Line::new();
            let _ = write!(
                l,
                "faults_escape level={name} index={i} checkpoint={} site={} fraction={} evaluation={}",
                draw.checkpoint,
                draw.site.name(),
                draw.fraction,
                draw.evaluation
            );
            l.emit(out);
        }
        if (i + 1 - FIRST) % PROGRESS_EVERY == 0 {
            let mut l = rt::Line::new();
            let t = tallies.total;
            let _ = write!(
                l,
                "faults_progress level={name} done={} detected={} escaped={}",
                i + 1 - FIRST,
                t.detected,
                t.escaped
            );
            l.emit(out);
        }
    }
    let ticks_ns = (rt::ticks() - t0) * rt::NS_PER_TICK;
    let mut l = rt::Line::new();
    let _ = write!(l, "faults level={name} ");
    let _ = write_tally(&mut l, &tallies.total);
    let _ = write!(l, " checkpoints={taken} seed={SEED} first={FIRST} ticks_ns={ticks_ns}");
    l.emit(out);
    for (site, t) in tallies.sites(protection) {
        let mut l = rt::Line::new();
        let _ = write!(l, "faults_site level={name} site={} ", Site::name(site));
        let _ = write_tally(&mut l, &t);
        l.emit(out);
    }
    tallies.total
}

fn write_tally(w: &mut impl core::fmt::Write, t: &Tally) -> core::fmt::Result {
    write!(
        w,
        "injections={} harmless={} detected={} rejected={} escaped={} crashed={}",
        t.injections, t.harmless, t.detected, t.rejected, t.escaped, t.crashed
    )
}
