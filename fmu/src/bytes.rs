//! A tiny, explicit little-endian encoding for FMU states (no external format crate: the layout
//! is part of `fmi2SerializeFMUstate`'s output and must not change with a dependency).

use crate::Error;

/// 64-bit FNV-1a of `data` (the checksum that ends a serialised FMU state).
pub fn fnv1a64(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Appends values to a byte vector.
#[derive(Debug, Default)]
pub struct Writer {
    /// The bytes so far.
    pub buf: Vec<u8>,
}

impl Writer {
    /// An f64 (bit pattern, so NaN payloads and -0.0 survive).
    pub fn f64(&mut self, x: f64) {
        self.buf.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    /// A u64.
    pub fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    /// An i32.
    pub fn i32(&mut self, x: i32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    /// A bool.
    pub fn bool(&mut self, x: bool) {
        self.buf.push(x as u8);
    }
    /// Length-prefixed bytes.
    pub fn bytes(&mut self, x: &[u8]) {
        self.u64(x.len() as u64);
        self.buf.extend_from_slice(x);
    }
    /// Length-prefixed UTF-8.
    pub fn str(&mut self, x: &str) {
        self.bytes(x.as_bytes());
    }
    /// A slice of f64.
    pub fn f64s(&mut self, xs: &[f64]) {
        self.u64(xs.len() as u64);
        for &x in xs {
            self.f64(x);
        }
    }
}

/// Reads what [`Writer`] wrote; every read checks the length left.
#[derive(Debug)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Read from `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], Error> {
        if self.buf.len() - self.pos < n {
            return Err(Error::State(format!(
                "truncated: {what} needs {n} bytes at offset {}, {} left",
                self.pos,
                self.buf.len() - self.pos
            )));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    /// An f64.
    pub fn f64(&mut self) -> Result<f64, Error> {
        let b = self.take(8, "f64")?;
        Ok(f64::from_bits(u64::from_le_bytes(
            b.try_into().expect("8 bytes"),
        )))
    }
    /// A u64.
    pub fn u64(&mut self) -> Result<u64, Error> {
        let b = self.take(8, "u64")?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    /// An i32.
    pub fn i32(&mut self) -> Result<i32, Error> {
        let b = self.take(4, "i32")?;
        Ok(i32::from_le_bytes(b.try_into().expect("4 bytes")))
    }
    /// A bool (0 or 1).
    pub fn bool(&mut self) -> Result<bool, Error> {
        match self.take(1, "bool")?[0] {
            0 => Ok(false),
            1 => Ok(true),
            x => Err(Error::State(format!(
                "byte {x} at offset {} is not a bool",
                self.pos - 1
            ))),
        }
    }
    /// Length-prefixed bytes.
    pub fn bytes(&mut self) -> Result<&'a [u8], Error> {
        let n = self.u64()?;
        let n = usize::try_from(n).map_err(|_| Error::State(format!("length {n} too large")))?;
        self.take(n, "byte string")
    }
    /// Length-prefixed UTF-8.
    pub fn str(&mut self) -> Result<&'a str, Error> {
        let b = self.bytes()?;
        std::str::from_utf8(b).map_err(|e| Error::State(format!("string is not UTF-8: {e}")))
    }
    /// A vector of f64 of exactly `n` elements.
    pub fn f64s_exact(&mut self, n: usize, what: &str) -> Result<Vec<f64>, Error> {
        let len = self.u64()?;
        if len != n as u64 {
            return Err(Error::State(format!("{what}: {len} values, expected {n}")));
        }
        (0..n).map(|_| self.f64()).collect()
    }
    /// True when everything was read.
    pub fn at_end(&self) -> bool {
        self.pos == self.buf.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_known_answers() {
        // published FNV-1a 64 test vectors
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn round_trip_and_truncation() {
        let mut w = Writer::default();
        w.f64(-0.0);
        w.f64(f64::NAN);
        w.i32(-7);
        w.bool(true);
        w.str("héllo");
        w.f64s(&[1.0, 2.0]);
        let mut r = Reader::new(&w.buf);
        assert_eq!(r.f64().unwrap().to_bits(), (-0.0f64).to_bits());
        assert!(r.f64().unwrap().is_nan());
        assert_eq!(r.i32().unwrap(), -7);
        assert!(r.bool().unwrap());
        assert_eq!(r.str().unwrap(), "héllo");
        assert_eq!(r.f64s_exact(2, "x").unwrap(), vec![1.0, 2.0]);
        assert!(r.at_end());
        for cut in 0..w.buf.len() {
            let mut r = Reader::new(&w.buf[..cut]);
            let ok = (|| -> Result<(), Error> {
                r.f64()?;
                r.f64()?;
                r.i32()?;
                r.bool()?;
                r.str()?;
                r.f64s_exact(2, "x")?;
                Ok(())
            })();
            assert!(ok.is_err());
        }
    }
}
