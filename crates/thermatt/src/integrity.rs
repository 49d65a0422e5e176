//! Upset tolerance (issue 11): a checksum over the estimator's configuration and state, and the word-level
//! visitor that both the checksum and the fault-injection harness walk.
//!
//! A backup attitude system must keep working after the single-event upsets that may have disabled the primary
//! one. The estimator therefore seals what it keeps:
//!
//! * **Configuration** — the sensor table (plate specs, normals, coatings, the inverse solvers' constant model
//!   coefficients), the orbit and Sun models, the solver settings — is fixed after set-up. Its CRC-32C is stored
//!   when the estimator is built and checked before every solve.
//! * **State** — each channel's inverse-solver buffers, flux history and health, and the previous solution — changes
//!   with every sample. It is re-sealed after every change and checked before it is used.
//!
//! Every type the estimator keeps implements [`Visit`]: it offers each of its words to a [`Visitor`]. The
//! [`Crc`] visitor folds them into a CRC-32C (the Castagnoli polynomial, via the `crc` crate with a 1 KiB table);
//! the fault-injection visitor ([`BitFlip`]) counts the words and flips one bit in one of them. Enum
//! discriminants and `&'static` pointers are part of the checksum ([`Visitor::tag`]) but are never flipped: in Rust
//! an invalid discriminant or pointer is undefined behaviour, whereas every bit pattern of a float or an integer
//! is a valid value. Booleans are "flipped" by negation, which is what a flip of their low bit does.

use nalgebra::{RealField, Vector3};

#[cfg(feature = "upset-protection")]
pub mod injection;
mod words;

/// CRC-32C (iSCSI / Castagnoli), table-driven with one 256-entry table (1 KiB of flash).
const CASTAGNOLI: crc::Crc<u32, crc::Table<1>> = crc::Crc::<u32, crc::Table<1>>::new(&crc::CRC_32_ISCSI);

/// Receives the words of a value, in a fixed order.
pub trait Visitor {
    /// A double.
    fn f64(&mut self, x: &mut f64);
    /// A value of the estimator's scalar type (f32 or f64).
    fn real<T: RealField + Copy>(&mut self, x: &mut T);
    /// An unsigned integer.
    fn usize(&mut self, x: &mut usize);
    /// A 16-bit word (flag sets, channel masks).
    fn u16(&mut self, x: &mut u16);
    /// A boolean.
    fn bool(&mut self, x: &mut bool);
    /// A word that is checksummed but never modified: an enum discriminant or a pointer's address.
    fn tag(&mut self, word: u64);
    /// A foreign value without public fields, checksummed through its `Debug` text and never modified. The
    /// default ignores it.
    fn debug(&mut self, _value: &dyn core::fmt::Debug) {}
}

/// A value whose words can be visited.
pub trait Visit {
    /// Offers every word to `v`, in a fixed order.
    fn visit<V: Visitor>(&mut self, v: &mut V);
}

impl Visit for f64 {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        v.f64(self);
    }
}

impl Visit for usize {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        v.usize(self);
    }
}

impl Visit for u16 {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        v.u16(self);
    }
}

impl Visit for bool {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        v.bool(self);
    }
}

impl<W: Visit, const N: usize> Visit for [W; N] {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        for w in self.iter_mut() {
            w.visit(v);
        }
    }
}

impl<W: Visit> Visit for Option<W> {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        match self {
            None => v.tag(0),
            Some(w) => {
                v.tag(1);
                w.visit(v);
            }
        }
    }
}

impl<A: Visit, B: Visit> Visit for (A, B) {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        self.0.visit(v);
        self.1.visit(v);
    }
}

/// Visits a generic scalar (the estimator's T).
pub fn real<T: RealField + Copy, V: Visitor>(x: &mut T, v: &mut V) {
    v.real(x);
}

/// Visits a vector of the estimator's scalar type.
pub fn vector3<T: RealField + Copy, V: Visitor>(x: &mut Vector3<T>, v: &mut V) {
    for c in x.iter_mut() {
        v.real(c);
    }
}

/// Visits an array of the estimator's scalar type.
pub fn reals<T: RealField + Copy, V: Visitor, const N: usize>(x: &mut [T; N], v: &mut V) {
    for c in x.iter_mut() {
        v.real(c);
    }
}

/// Checksums a `&'static str` by address and length (its bytes live in flash and cannot be upset in RAM).
pub fn static_str<V: Visitor>(s: &'static str, v: &mut V) {
    v.tag(s.as_ptr() as usize as u64);
    v.tag(s.len() as u64);
}

/// The CRC-32C of the visited words.
pub struct Crc {
    digest: crc::Digest<'static, u32, crc::Table<1>>,
}

impl Default for Crc {
    fn default() -> Self {
        Self::new()
    }
}

impl Crc {
    /// An empty checksum.
    pub fn new() -> Self {
        Crc {
            digest: CASTAGNOLI.digest(),
        }
    }

    /// The checksum of everything `value` visits.
    pub fn of<W: Visit + ?Sized>(value: &mut W) -> u32 {
        let mut c = Crc::new();
        value.visit(&mut c);
        c.finish()
    }

    /// The checksum so far.
    pub fn finish(self) -> u32 {
        self.digest.finalize()
    }

    fn bytes(&mut self, b: &[u8]) {
        self.digest.update(b);
    }
}

/// The bits of a scalar of the estimator's type, as a word of its own width (f32 → 32 bits, f64 → 64 bits).
///
/// The value goes through f64, which represents every f32 exactly, so an f32 keeps its own bit pattern.
fn scalar_bits<T: RealField + Copy>(x: T) -> (u64, u32) {
    let d: f64 = x.to_subset().unwrap_or(f64::NAN);
    if core::mem::size_of::<T>() == 4 {
        #[allow(clippy::cast_possible_truncation)]
        let f = d as f32;
        (u64::from(f.to_bits()), 32)
    } else {
        (d.to_bits(), 64)
    }
}

fn scalar_from_bits<T: RealField + Copy>(bits: u64, width: u32) -> T {
    if width == 32 {
        #[allow(clippy::cast_possible_truncation)]
        let f = f32::from_bits(bits as u32);
        nalgebra::convert::<f64, T>(f64::from(f))
    } else {
        nalgebra::convert::<f64, T>(f64::from_bits(bits))
    }
}

impl Visitor for Crc {
    fn f64(&mut self, x: &mut f64) {
        self.bytes(&x.to_bits().to_le_bytes());
    }
    fn real<T: RealField + Copy>(&mut self, x: &mut T) {
        let (bits, width) = scalar_bits(*x);
        if width == 32 {
            #[allow(clippy::cast_possible_truncation)]
            self.bytes(&(bits as u32).to_le_bytes());
        } else {
            self.bytes(&bits.to_le_bytes());
        }
    }
    fn usize(&mut self, x: &mut usize) {
        self.bytes(&(*x as u64).to_le_bytes());
    }
    fn u16(&mut self, x: &mut u16) {
        self.bytes(&x.to_le_bytes());
    }
    fn bool(&mut self, x: &mut bool) {
        self.bytes(&[u8::from(*x)]);
    }
    fn tag(&mut self, word: u64) {
        self.bytes(&word.to_le_bytes());
    }
    fn debug(&mut self, value: &dyn core::fmt::Debug) {
        // Writing into the digest cannot fail.
        let _ = core::fmt::write(self, format_args!("{value:?}"));
    }
}

impl core::fmt::Write for Crc {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        self.bytes(s.as_bytes());
        Ok(())
    }
}

/// Counts the flippable bits of a value, or flips one of them (the fault-injection harness).
///
/// Bits are numbered across the words in visiting order: each f64 and usize has 64, each f32 32, each u16 16 and
/// each bool 1. Tags (discriminants, pointers) have none.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BitFlip {
    /// The bit to flip; `None` only counts.
    pub target: Option<u64>,
    /// Bits seen so far (after a visit: the total).
    pub seen: u64,
    /// Whether the target was reached and flipped.
    pub flipped: bool,
}

impl BitFlip {
    /// A counter.
    pub fn count() -> Self {
        BitFlip {
            target: None,
            seen: 0,
            flipped: false,
        }
    }

    /// Flips bit `target`.
    pub fn at(target: u64) -> Self {
        BitFlip {
            target: Some(target),
            seen: 0,
            flipped: false,
        }
    }

    /// The number of flippable bits of `value`.
    pub fn bits_of<W: Visit + ?Sized>(value: &mut W) -> u64 {
        let mut c = BitFlip::count();
        value.visit(&mut c);
        c.seen
    }

    /// If the target bit lies in the next `width` bits, the bit's index within them.
    fn take(&mut self, width: u32) -> Option<u32> {
        let start = self.seen;
        self.seen += u64::from(width);
        match self.target {
            Some(t) if !self.flipped && t >= start && t < self.seen => {
                self.flipped = true;
                u32::try_from(t - start).ok()
            }
            _ => None,
        }
    }
}

impl Visitor for BitFlip {
    fn f64(&mut self, x: &mut f64) {
        if let Some(b) = self.take(64) {
            *x = f64::from_bits(x.to_bits() ^ (1u64 << b));
        }
    }
    fn real<T: RealField + Copy>(&mut self, x: &mut T) {
        let (bits, width) = scalar_bits(*x);
        if let Some(b) = self.take(width) {
            *x = scalar_from_bits(bits ^ (1u64 << b), width);
        }
    }
    fn usize(&mut self, x: &mut usize) {
        if let Some(b) = self.take(usize::BITS) {
            *x ^= 1usize << b;
        }
    }
    fn u16(&mut self, x: &mut u16) {
        if let Some(b) = self.take(16) {
            *x ^= 1u16 << b;
        }
    }
    fn bool(&mut self, x: &mut bool) {
        if self.take(1).is_some() {
            *x = !*x;
        }
    }
    fn tag(&mut self, _word: u64) {}
}

/// Which protections the estimator applies (see the module docs and `docs/RELIABILITY.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Protection {
    /// Check the configuration CRC before every solve and the state CRC before every use.
    pub checksums: bool,
    /// Recompute the estimate's residual from the sealed inputs and a freshly built epoch before returning it.
    pub self_check: bool,
    /// Run the whole estimate twice from the sealed state and compare the results bit for bit.
    pub dual_execution: bool,
}

impl Protection {
    /// Everything off: the unprotected baseline of the fault-injection study.
    pub const NONE: Protection = Protection {
        checksums: false,
        self_check: false,
        dual_execution: false,
    };
    /// Checksums and the self-check; no dual execution (the default: about 10 % of a warm estimate's cost).
    pub const STANDARD: Protection = Protection {
        checksums: true,
        self_check: true,
        dual_execution: false,
    };
    /// Everything on (about twice the cost of [`Protection::STANDARD`]).
    pub const FULL: Protection = Protection {
        checksums: true,
        self_check: true,
        dual_execution: true,
    };
}

impl Default for Protection {
    fn default() -> Self {
        Protection::STANDARD
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Copy, PartialEq)]
    struct Sample {
        a: f64,
        b: [f32; 2],
        n: usize,
        on: bool,
        o: Option<f64>,
    }

    impl Visit for Sample {
        fn visit<V: Visitor>(&mut self, v: &mut V) {
            self.a.visit(v);
            reals(&mut self.b, v);
            self.n.visit(v);
            self.on.visit(v);
            self.o.visit(v);
        }
    }

    fn sample() -> Sample {
        Sample {
            a: 1.5,
            b: [2.0, -3.25],
            n: 7,
            on: true,
            o: Some(4.0),
        }
    }

    #[test]
    fn crc_is_the_standard_crc32c() {
        // The CRC-32C check value: "123456789" → 0xE3069283 (RFC 3720, B.4).
        let mut c = Crc::new();
        c.bytes(b"123456789");
        assert_eq!(c.finish(), 0xE306_9283);
    }

    #[test]
    fn every_single_bit_flip_changes_the_crc_and_is_undone_by_a_second_flip() {
        let mut s = sample();
        let reference = Crc::of(&mut s);
        let bits = BitFlip::bits_of(&mut s);
        // f64 + 2 × f32 + usize + bool + f64 inside the Option.
        assert_eq!(bits, 64 + 64 + 64 + 1 + 64);
        for bit in 0..bits {
            let mut f = BitFlip::at(bit);
            s.visit(&mut f);
            assert!(f.flipped, "bit {bit}");
            assert_ne!(Crc::of(&mut s), reference, "bit {bit} undetected");
            let mut g = BitFlip::at(bit);
            s.visit(&mut g);
            assert_eq!(Crc::of(&mut s), reference, "bit {bit} not restored");
        }
        assert_eq!(s.b, sample().b);
    }

    #[test]
    fn f32_flips_stay_in_the_f32_pattern() {
        let mut x = [1.0_f32];
        let mut f = BitFlip::at(31);
        reals(&mut x, &mut f);
        assert_eq!(x[0], -1.0);
        let mut f = BitFlip::at(0);
        reals(&mut x, &mut f);
        assert_eq!(x[0].to_bits(), (-1.0_f32).to_bits() ^ 1);
    }
}
