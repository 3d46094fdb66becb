//! Panic-free formatting of trace lines into a fixed buffer, without `core::fmt` (whose
//! machinery would bring panic paths and a few KiB of flash into the no-panic build).
#![forbid(unsafe_code)]

/// Capacity of a trace line.
pub const LINE_CAP: usize = 240;

/// A line of text being built. Text past [`LINE_CAP`] bytes is dropped (and marked with `~`).
#[derive(Clone, Debug)]
pub struct Line {
    buf: [u8; LINE_CAP],
    len: usize,
}

impl Default for Line {
    fn default() -> Self {
        Self::new()
    }
}

impl Line {
    /// An empty line.
    pub const fn new() -> Self {
        Self {
            buf: [0; LINE_CAP],
            len: 0,
        }
    }

    /// Empties the line.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// The bytes written so far.
    pub fn as_bytes(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or(&[])
    }

    /// The text written so far (always ASCII).
    pub fn as_str(&self) -> &str {
        core::str::from_utf8(self.as_bytes()).unwrap_or("~")
    }

    /// Appends one byte.
    pub fn byte(&mut self, b: u8) -> &mut Self {
        match self.buf.get_mut(self.len) {
            Some(slot) => {
                *slot = b;
                self.len += 1;
            }
            None => {
                if let Some(last) = self.buf.last_mut() {
                    *last = b'~';
                }
            }
        }
        self
    }

    /// Appends a string.
    pub fn str(&mut self, s: &str) -> &mut Self {
        for &b in s.as_bytes() {
            self.byte(b);
        }
        self
    }

    /// Appends an unsigned decimal.
    pub fn u64(&mut self, v: u64) -> &mut Self {
        let mut digits = [0u8; 20];
        let mut n = 0usize;
        let mut x = v;
        loop {
            if let Some(d) = digits.get_mut(n) {
                *d = b'0' + (x % 10) as u8;
            }
            n += 1;
            x /= 10;
            if x == 0 || n >= digits.len() {
                break;
            }
        }
        for i in (0..n).rev() {
            if let Some(&d) = digits.get(i) {
                self.byte(d);
            }
        }
        self
    }

    /// Appends a signed decimal.
    pub fn i64(&mut self, v: i64) -> &mut Self {
        if v < 0 {
            self.byte(b'-');
        }
        self.u64(v.unsigned_abs())
    }

    /// Appends `0x` and eight lower-case hex digits.
    pub fn hex32(&mut self, v: u32) -> &mut Self {
        self.str("0x");
        for k in (0..8).rev() {
            let nib = ((v >> (4 * k)) & 0xF) as u8;
            self.byte(if nib < 10 {
                b'0' + nib
            } else {
                b'a' + nib - 10
            });
        }
        self
    }

    /// Appends ` key=` (a field separator and name).
    pub fn key(&mut self, k: &str) -> &mut Self {
        self.byte(b' ').str(k).byte(b'=')
    }

    /// Appends `round(v · 1000)` as a signed decimal (NaN prints as `nan`).
    pub fn milli(&mut self, v: f32) -> &mut Self {
        if v.is_nan() {
            return self.str("nan");
        }
        let m = libm_round(v * 1000.0);
        self.i64(m)
    }
}

fn libm_round(x: f32) -> i64 {
    // `as` saturates, so huge values print as i64 limits rather than panicking.
    let r = if x >= 0.0 { x + 0.5 } else { x - 0.5 };
    r as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_numbers() {
        let mut l = Line::new();
        l.str("a")
            .key("n")
            .u64(0)
            .key("m")
            .i64(-1234)
            .key("h")
            .hex32(0xCBF4_3926)
            .key("r")
            .milli(-9.5);
        assert_eq!(l.as_str(), "a n=0 m=-1234 h=0xcbf43926 r=-9500");
        l.clear();
        l.u64(u64::MAX);
        assert_eq!(l.as_str(), "18446744073709551615");
    }

    #[test]
    fn overflow_is_marked_not_a_panic() {
        let mut l = Line::new();
        for _ in 0..LINE_CAP + 10 {
            l.byte(b'x');
        }
        assert_eq!(l.as_bytes().len(), LINE_CAP);
        assert_eq!(l.as_bytes().last(), Some(&b'~'));
    }
}
