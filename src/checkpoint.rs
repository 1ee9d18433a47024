//! The one checkpoint codec of the C ABI, the `fretting` program and the FMU.
//!
//! Layout (little-endian): magic `FRETCKPT`, format version (u32), kind (u32: solver
//! state, run, FMU state), the fingerprint of the model (u64), payload length (u64),
//! the payload, and a checksum (u64) over everything before it. Integers are stored as
//! u64, reals as f64. Opening an image checks the checksum first (a flipped byte is
//! reported as corruption), then the version, the kind and the fingerprint (an image of
//! another model with the same number of nodes is refused); decoding validates every
//! value: finite numbers and sizes here, and what each type reads through it (the state's
//! non-negative wear and known statuses, `State::read`).
use crate::error::{invalid, Error, Result};
pub use crate::hash::Hasher;

const MAGIC: &[u8; 8] = b"FRETCKPT";
/// The format version written; images of other versions are refused (2: run
/// checkpoints carry the counts of contact on the patch's edge; 3: and the wear rule's
/// excess over the trapezoidal rule; 4: a state's last increment carries its
/// contact-entry wear and the rule's excess, run checkpoints cycle jumping's size and
/// counts; 5: chord steps counted in a state's last increment and in run checkpoints;
/// 6: run checkpoints carry adaptive stepping's sub-steps per kept phase and totals;
/// 7: and the rows and snapshots of the run folder, which a resume checks; 8: a state's
/// last increment carries adaptive stepping's estimate of its worn volume's time error).
pub const VERSION: u32 = 8;
const HEADER: usize = 8 + 4 + 4 + 8 + 8;

/// What an image holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A solver state (the C ABI's checkpoint).
    Solver = 1,
    /// A run of a scene's program (`fretting run`).
    Run = 2,
    /// An FMU state (`fmi2SerializeFMUstate`).
    Fmu = 3,
}

impl Kind {
    fn name(v: u32) -> &'static str {
        match v {
            1 => "a solver state",
            2 => "a run of a scene",
            3 => "an FMU state",
            _ => "an unknown kind of state",
        }
    }
}

/// Builds an image.
pub struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    pub fn new(kind: Kind, fingerprint: u64) -> Writer {
        let mut buf = Vec::with_capacity(1024);
        buf.extend_from_slice(MAGIC);
        buf.extend_from_slice(&VERSION.to_le_bytes());
        buf.extend_from_slice(&(kind as u32).to_le_bytes());
        buf.extend_from_slice(&fingerprint.to_le_bytes());
        buf.extend_from_slice(&0u64.to_le_bytes());
        Writer { buf }
    }
    pub fn u64(&mut self, x: u64) -> &mut Self {
        self.buf.extend_from_slice(&x.to_le_bytes());
        self
    }
    pub fn usize(&mut self, x: usize) -> &mut Self {
        self.u64(x as u64)
    }
    pub fn f64(&mut self, x: f64) -> &mut Self {
        self.u64(x.to_bits())
    }
    pub fn f64s(&mut self, v: &[f64]) -> &mut Self {
        self.buf.reserve(8 * v.len());
        v.iter().for_each(|x| {
            self.f64(*x);
        });
        self
    }
    pub fn bytes(&mut self, b: &[u8]) -> &mut Self {
        self.usize(b.len());
        self.buf.extend_from_slice(b);
        self
    }
    /// The finished image: payload length and checksum filled in.
    pub fn finish(mut self) -> Vec<u8> {
        let len = (self.buf.len() - HEADER) as u64;
        self.buf[HEADER - 8..HEADER].copy_from_slice(&len.to_le_bytes());
        let sum = Hasher::default().bytes(&self.buf).finish();
        self.buf.extend_from_slice(&sum.to_le_bytes());
        self.buf
    }
}

/// Which model an image may come from (`Reader::open`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// The model of this fingerprint only.
    Same(u64),
    /// Any model: the reader of the payload checks its sizes (a state carried onto a
    /// changed body of the same contact nodes, `Solver::carry`).
    Any,
}

/// Reads an image opened by `Reader::open`.
pub struct Reader<'a> {
    payload: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    /// Checks the image's integrity and that it is `kind` for the model of `fingerprint`.
    pub fn open(bytes: &'a [u8], kind: Kind, fingerprint: Model) -> Result<Reader<'a>> {
        if bytes.len() < HEADER + 8 || &bytes[..8] != MAGIC {
            return invalid!(
                "checkpoint",
                "not a fretting checkpoint (the buffer does not start with its header)"
            );
        }
        // The length the header declares, before anything beyond the header is read: a
        // buffer length passed too large (a C caller's) is refused, not read past.
        let declared = u64::from_le_bytes(bytes[HEADER - 8..HEADER].try_into().unwrap());
        let whole = declared.saturating_add((HEADER + 8) as u64);
        if whole != bytes.len() as u64 {
            return invalid!(
                "checkpoint",
                "the buffer holds {} bytes, the checkpoint's header says {whole} (truncated, or a wrong length passed)",
                bytes.len()
            );
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if Hasher::default().bytes(body).finish() != u64::from_le_bytes(sum.try_into().unwrap()) {
            return invalid!(
                "checkpoint",
                "the checkpoint is corrupted or truncated (checksum mismatch)"
            );
        }
        let u32_at = |k: usize| u32::from_le_bytes(body[k..k + 4].try_into().unwrap());
        let u64_at = |k: usize| u64::from_le_bytes(body[k..k + 8].try_into().unwrap());
        if u32_at(8) != VERSION {
            return invalid!(
                "checkpoint",
                "checkpoint format version {}, this library reads version {VERSION}",
                u32_at(8)
            );
        }
        if u32_at(12) != kind as u32 {
            return invalid!(
                "checkpoint",
                "the checkpoint holds {}, expected {}",
                Kind::name(u32_at(12)),
                Kind::name(kind as u32)
            );
        }
        if let Model::Same(fingerprint) = fingerprint {
            if u64_at(16) != fingerprint {
                return invalid!("checkpoint", "the checkpoint belongs to a different model (fingerprint {:016x}, this model's is {fingerprint:016x}: other stiffness, surface, weights, mu or k)", u64_at(16));
            }
        }
        let payload = &body[HEADER..];
        if u64_at(24) != payload.len() as u64 {
            return invalid!(
                "checkpoint",
                "the checkpoint's payload length does not match its header"
            );
        }
        Ok(Reader { payload, at: 0 })
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        match self.payload.get(self.at..self.at.saturating_add(n)) {
            Some(b) => {
                self.at += n;
                Ok(b)
            }
            None => invalid!(
                "checkpoint",
                "the checkpoint ends early (its payload does not hold the state of this model)"
            ),
        }
    }
    pub fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    /// A count that must not exceed `max` (names `what` otherwise).
    pub fn count(&mut self, what: &str, max: usize) -> Result<usize> {
        let v = self.u64()?;
        if v > max as u64 {
            return invalid!("checkpoint", "{what} = {v} exceeds {max}");
        }
        Ok(v as usize)
    }
    /// A finite real.
    pub fn f64(&mut self, what: &str) -> Result<f64> {
        let x = f64::from_bits(self.u64()?);
        if !x.is_finite() {
            return Err(Error::NonFinite { key: format!("checkpoint.{what}"), value: x });
        }
        Ok(x)
    }
    /// `n` finite reals.
    pub fn f64s(&mut self, what: &str, n: usize) -> Result<Vec<f64>> {
        let b = self.take(crate::sizes::product("checkpoint", n, 8)?)?;
        let v: Vec<f64> =
            b.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
        crate::error::check_finite(&format!("checkpoint.{what}"), &v)?;
        Ok(v)
    }
    pub fn bytes(&mut self, what: &str, max: usize) -> Result<&'a [u8]> {
        let n = self.count(&format!("length of {what}"), max)?;
        self.take(n)
    }
    /// Every byte of the payload must have been read.
    pub fn end(self) -> Result<()> {
        if self.at != self.payload.len() {
            return invalid!(
                "checkpoint",
                "the checkpoint holds {} more bytes than this model's state",
                self.payload.len() - self.at
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(kind: Kind, fp: u64) -> Vec<u8> {
        let mut w = Writer::new(kind, fp);
        w.u64(7).f64(1.5).f64s(&[1.0, 2.0]).bytes(b"scene");
        w.finish()
    }

    #[test]
    fn round_trip_and_every_refusal() {
        let b = image(Kind::Run, 42);
        let mut r = Reader::open(&b, Kind::Run, Model::Same(42)).unwrap();
        assert_eq!(
            (r.u64().unwrap(), r.f64("x").unwrap(), r.f64s("v", 2).unwrap()),
            (7, 1.5, vec![1.0, 2.0])
        );
        assert_eq!(r.bytes("name", 16).unwrap(), b"scene");
        r.end().unwrap();
        let refusal = |b: &[u8], kind: Kind, fp: u64| {
            Reader::open(b, kind, Model::Same(fp)).err().map(|e| e.to_string()).unwrap_or_default()
        };
        assert!(refusal(&b, Kind::Solver, 42).contains("holds a run of a scene"));
        assert!(refusal(&b, Kind::Run, 43).contains("different model"));
        assert!(refusal(&b[..b.len() - 1], Kind::Run, 42).contains("truncated"));
        // A length passed too large is refused from the header, before reading on.
        let padded = [&b[..], &[0u8; 64]].concat();
        assert!(refusal(&padded, Kind::Run, 42).contains("a wrong length passed"));
        assert!(refusal(b"not a checkpoint at all, really not", Kind::Run, 42).contains("header"));
        for k in 0..b.len() {
            let mut c = b.clone();
            c[k] ^= 1;
            assert!(
                Reader::open(&c, Kind::Run, Model::Same(42)).is_err(),
                "byte {k} flipped and accepted"
            );
        }
        // A newer format version (with a valid checksum) is refused by its version.
        let mut v = b[..b.len() - 8].to_vec();
        v[8] = 9;
        let sum = Hasher::default().bytes(&v).finish();
        v.extend_from_slice(&sum.to_le_bytes());
        assert!(refusal(&v, Kind::Run, 42).contains("version 9"));
        // Reading past the payload, or leaving some of it, is refused too.
        let mut r = Reader::open(&b, Kind::Run, Model::Same(42)).unwrap();
        assert!(r.f64s("v", 100).is_err());
        let r = Reader::open(&b, Kind::Run, Model::Same(42)).unwrap();
        assert!(r.end().unwrap_err().to_string().contains("more bytes"));
    }
}
