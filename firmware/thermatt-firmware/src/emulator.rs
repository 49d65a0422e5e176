//! An emulated MAX31856 for the QEMU run and host tests: an [`SpiDevice`] that answers the real register protocol
//! (address byte, write bit, auto-increment; CR0/CR1 semantics; result registers in the datasheet formats),
//! driven by a simulated clock and a compiled-in plate-temperature trace.

use core::cell::Cell;
use core::convert::Infallible;

use embedded_hal::delay::DelayNs;
use embedded_hal::spi::{ErrorType, Operation, SpiDevice};

use crate::acquisition::MonotonicClock;
use crate::drivers::max31856::reg;
use crate::frontend::Faults;

include!(concat!(env!("OUT_DIR"), "/trace.rs"));

/// A simulated monotonic clock (µs), shared by reference between the delay, the emulated chips and the
/// acquisition layer.
#[derive(Debug, Default)]
pub struct SimClock {
    now_us: Cell<u64>,
}

impl SimClock {
    /// A clock at 0 µs.
    pub const fn new() -> Self {
        SimClock { now_us: Cell::new(0) }
    }

    /// The current time (µs).
    pub fn get_us(&self) -> u64 {
        self.now_us.get()
    }

    /// Moves time forward by `us`.
    pub fn advance_us(&self, us: u64) {
        self.now_us.set(self.now_us.get().saturating_add(us));
    }
}

impl MonotonicClock for &SimClock {
    fn now_us(&mut self) -> u64 {
        self.get_us()
    }
}

/// A delay that advances a [`SimClock`] instead of spinning.
#[derive(Debug)]
pub struct SimDelay<'a>(pub &'a SimClock);

impl DelayNs for SimDelay<'_> {
    fn delay_ns(&mut self, ns: u32) {
        self.0.advance_us(u64::from(ns).div_ceil(1000));
    }
}

/// How a trace's samples (0.01 °C) are stored.
#[derive(Debug, Clone, Copy)]
pub enum Samples {
    /// Every sample whole.
    Whole(&'static [i16]),
    /// Every `key_every`-th sample whole in `keys`, each other one as its i8 step from the previous sample in
    /// `deltas` (one entry per sample, 0 at keyframes): half the flash, lossless (`build.rs` checks that every
    /// step fits).
    Delta {
        /// Keyframe spacing (samples).
        key_every: usize,
        /// The keyframes.
        keys: &'static [i16],
        /// The steps.
        deltas: &'static [i8],
    },
}

impl Samples {
    /// Sample `i` (0.01 °C); `None` past the end.
    pub fn get(&self, i: usize) -> Option<i16> {
        match *self {
            Samples::Whole(s) => s.get(i).copied(),
            Samples::Delta {
                key_every,
                keys,
                deltas,
            } => {
                let k = i.checked_div(key_every)?;
                let key = *keys.get(k)?;
                let steps = deltas.get(k * key_every + 1..=i)?;
                Some(steps.iter().fold(key, |v, &d| v.wrapping_add(i16::from(d))))
            }
        }
    }
}

/// A temperature trace sampled every `dt_us`, in 0.01 °C.
#[derive(Debug, Clone, Copy)]
pub struct Trace {
    /// Sample interval (µs).
    pub dt_us: u64,
    /// Temperatures (0.01 °C).
    pub samples: Samples,
}

impl Trace {
    /// The ДРТП-1 orbit trace of `fixtures/ihcp/drtp1_orbit.csv` (5 s steps, sunlit and eclipse arcs).
    pub const DRTP1_ORBIT: Trace = Trace {
        dt_us: DRTP1_ORBIT_DT_US,
        samples: Samples::Whole(&DRTP1_ORBIT_CENTI_C),
    };

    /// Plate `plate` (0–5: +X +Y +Z −X −Y −Z) of the six-sensor case-2 window (`firmware/data/case2_window.csv`,
    /// 1 s steps from pass time [`Trace::CASE2_WINDOW_START_S`] = 0: sunlit, then the shadow entry at 1300 s).
    pub fn case2_window(plate: usize) -> Option<Trace> {
        let (keys, deltas) = (CASE2_WINDOW_KEYS.get(plate)?, CASE2_WINDOW_DELTAS.get(plate)?);
        Some(Trace {
            dt_us: CASE2_WINDOW_DT_US,
            samples: Samples::Delta {
                key_every: CASE2_WINDOW_KEY_EVERY,
                keys,
                deltas,
            },
        })
    }

    /// Pass time of the case-2 window's first sample (s).
    pub const CASE2_WINDOW_START_S: u32 = CASE2_WINDOW_START_S;
    /// Sample interval of the case-2 window (µs).
    pub const CASE2_WINDOW_DT_US: u64 = CASE2_WINDOW_DT_US;

    /// The temperature (°C) at `t_us`, `offset` samples into the trace (sample and hold); `None` past its end.
    pub fn celsius_at(&self, t_us: u64, offset: usize) -> Option<f32> {
        let i = usize::try_from(t_us / self.dt_us.max(1)).ok()?.checked_add(offset)?;
        self.samples.get(i).map(|c| f32::from(c) * 0.01)
    }
}

/// The emulated chip.
#[derive(Debug)]
pub struct EmulatedMax31856<'a> {
    regs: [u8; reg::COUNT],
    clock: &'a SimClock,
    trace: Trace,
    offset: usize,
    cold_junction_c: f32,
    one_shot_done_us: Option<u64>,
    open_circuit: bool,
    transactions: u32,
}

/// Encodes a hot-junction temperature in the LTCB format (19-bit, 2⁻⁷ °C) and a CJ temperature in the CJT format
/// (14-bit, 2⁻⁶ °C), both left-justified, as the chip presents them.
fn encode(tc_c: f32, cj_c: f32) -> ([u8; 3], [u8; 2]) {
    let tc = (libm::roundf(tc_c * 128.0) as i32).clamp(-(1 << 18), (1 << 18) - 1);
    let tc_bytes = ((tc << 5) as u32 & 0x00FF_FFFF).to_be_bytes();
    let cj = (libm::roundf(cj_c * 64.0) as i32).clamp(-(1 << 13), (1 << 13) - 1);
    let cj_bytes = (((cj << 2) as u32 & 0xFFFF) as u16).to_be_bytes();
    let [_, b2, b1, b0] = tc_bytes;
    ([b2, b1, b0], cj_bytes)
}

impl<'a> EmulatedMax31856<'a> {
    /// A chip in its power-on state whose thermocouple follows `trace` from sample `offset`, with the cold
    /// junction at `cold_junction_c`.
    pub fn new(clock: &'a SimClock, trace: Trace, offset: usize, cold_junction_c: f32) -> Self {
        let mut regs = [0u8; reg::COUNT];
        // power-on values (datasheet memory map)
        for (r, v) in regs.iter_mut().zip([
            0x00u8, 0x03, 0xFF, 0x7F, 0xC0, 0x7F, 0xFF, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
        ]) {
            *r = v;
        }
        EmulatedMax31856 {
            regs,
            clock,
            trace,
            offset,
            cold_junction_c,
            one_shot_done_us: None,
            open_circuit: false,
            transactions: 0,
        }
    }

    /// Simulates a broken thermocouple wire (the next conversions report OPEN).
    pub fn set_open_circuit(&mut self, open: bool) {
        self.open_circuit = open;
    }

    /// SPI transactions served so far.
    pub fn transactions(&self) -> u32 {
        self.transactions
    }

    /// One conversion at the current time into the result registers.
    fn convert(&mut self) {
        let mut sr = Faults::NONE.0;
        let tc = match self.trace.celsius_at(self.clock.get_us(), self.offset) {
            Some(c) if !self.open_circuit => c,
            // open circuit (or the trace ran out): the input floats to a rail
            _ => {
                sr |= Faults::OPEN.0 | Faults::TC_RANGE.0;
                2047.0
            }
        };
        let ([b2, b1, b0], [cjh, cjl]) = encode(tc, self.cold_junction_c);
        let results = [cjh, cjl, b2, b1, b0, sr];
        for (r, v) in self.regs.iter_mut().skip(usize::from(reg::CJTH)).zip(results) {
            *r = v;
        }
    }

    fn get(&self, address: u8) -> u8 {
        self.regs.get(usize::from(address)).copied().unwrap_or(0)
    }

    fn set(&mut self, address: u8, value: u8) {
        if let Some(r) = self.regs.get_mut(usize::from(address)) {
            *r = value;
        }
    }

    /// Conversion time of the current configuration (µs): the driver's maximum.
    fn conversion_time_us(&self) -> u64 {
        let cr0 = self.get(reg::CR0);
        let avg = 1u64 << ((self.get(reg::CR1) >> reg::CR1_AVGSEL_SHIFT) & 0x7).min(4);
        if cr0 & reg::CR0_50HZ != 0 {
            185_000 + (avg - 1) * 40_000
        } else {
            155_000 + (avg - 1) * 33_334
        }
    }

    /// Brings the result registers up to date before the host reads them.
    fn update(&mut self) {
        let cr0 = self.get(reg::CR0);
        if cr0 & reg::CR0_CMODE != 0 {
            self.convert();
        } else if let Some(done) = self.one_shot_done_us {
            if self.clock.get_us() >= done {
                self.convert();
                self.set(reg::CR0, cr0 & !reg::CR0_1SHOT);
                self.one_shot_done_us = None;
            }
        }
    }

    fn write_reg(&mut self, address: u8, value: u8) {
        match address {
            0x00 => {
                // FAULTCLR is self-clearing; 1SHOT starts a conversion
                let v = value & !reg::CR0_FAULTCLR;
                if v & reg::CR0_1SHOT != 0 && v & reg::CR0_CMODE == 0 {
                    self.one_shot_done_us = Some(self.clock.get_us() + self.conversion_time_us());
                }
                self.set(reg::CR0, v);
            }
            // 0Ch–0Fh are read-only
            0x01..=0x0B => self.set(address, value),
            _ => {}
        }
    }

    fn byte(&mut self, state: &mut Option<(bool, u8)>, out: u8) -> u8 {
        match *state {
            None => {
                *state = Some((out & reg::WRITE != 0, out & 0x0F));
                0xFF
            }
            Some((write, address)) => {
                let value = if write {
                    self.write_reg(address, out);
                    0xFF
                } else {
                    self.get(address)
                };
                // auto-increment, wrapping within the 16 registers
                *state = Some((write, (address + 1) % reg::COUNT as u8));
                value
            }
        }
    }
}

impl ErrorType for EmulatedMax31856<'_> {
    type Error = Infallible;
}

impl SpiDevice for EmulatedMax31856<'_> {
    fn transaction(&mut self, operations: &mut [Operation<'_, u8>]) -> Result<(), Infallible> {
        self.transactions = self.transactions.wrapping_add(1);
        self.update();
        let mut state = None;
        for op in operations {
            match op {
                Operation::Write(w) => {
                    for &b in w.iter() {
                        self.byte(&mut state, b);
                    }
                }
                Operation::Read(r) => {
                    for b in r.iter_mut() {
                        *b = self.byte(&mut state, 0x00);
                    }
                }
                Operation::Transfer(r, w) => {
                    let n = r.len().max(w.len());
                    for i in 0..n {
                        let v = self.byte(&mut state, w.get(i).copied().unwrap_or(0));
                        if let Some(slot) = r.get_mut(i) {
                            *slot = v;
                        }
                    }
                }
                Operation::TransferInPlace(buf) => {
                    for b in buf.iter_mut() {
                        *b = self.byte(&mut state, *b);
                    }
                }
                Operation::DelayNs(ns) => self.clock.advance_us(u64::from(*ns).div_ceil(1000)),
            }
        }
        Ok(())
    }
}
