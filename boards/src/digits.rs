//! Decimal formatting without `core::fmt`, for the panic handler's line number (host-tested).
#![forbid(unsafe_code)]

/// Decimal digits of `v` into `buf`; the written tail.
pub fn decimal(mut v: u32, buf: &mut [u8; 10]) -> &[u8] {
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 || i == 0 {
            break;
        }
    }
    &buf[i..]
}

#[cfg(test)]
mod tests {
    use super::decimal;

    #[test]
    fn decimal_digits_cover_zero_and_the_largest_line() {
        let mut b = [0u8; 10];
        assert_eq!(decimal(0, &mut b), b"0");
        assert_eq!(decimal(407, &mut b), b"407");
        assert_eq!(decimal(u32::MAX, &mut b), b"4294967295");
    }
}
