//! Framed binary blobs for models, checkpoints and scenarios.
//!
//! Models are trained on the ground and uplinked; checkpoints go the other way. Both cross a
//! link that can truncate, pad or flip bits, and both are read by software that must not trust
//! them. Every blob is therefore wrapped in a frame that is checked completely before a single
//! payload byte is interpreted:
//!
//! ```text
//! offset  size  field
//! 0       4     magic "SHMP"
//! 4       2     format version, u16 little-endian (FORMAT_VERSION)
//! 6       2     blob kind, u16 little-endian (BlobKind)
//! 8       4     payload length n, u32 little-endian
//! 12      n     payload (postcard)
//! 12 + n  4     CRC-32 (IEEE 802.3) of bytes 0 .. 12 + n, u32 little-endian
//! ```
//!
//! [`decode`] checks, in this order: the buffer holds a header, the magic, the version, the
//! kind, that the buffer is exactly header + n + 4 bytes long (shorter is
//! [`CodecError::Truncated`], longer is [`CodecError::LengthMismatch`]), the CRC, and finally
//! that postcard decodes the payload and consumes all of it. A decoded model is then rebuilt
//! through its checked constructor (the `*Wire::into_*` methods), so a blob with a valid frame
//! but an invalid model is refused with [`CodecError::Invalid`].
//!
//! Payloads are plain serde types with `heapless` containers, so encoding and decoding need no
//! allocator; a sequence longer than the capacity of the receiving type is
//! [`CodecError::Malformed`].

use core::fmt;

use heapless::Vec;
use serde::{Deserialize, Serialize};

use crate::model::{ClassConditional, LowRankGaussian, ModelError, Pca};

/// The four bytes every blob starts with.
pub const MAGIC: [u8; 4] = *b"SHMP";

/// The only format version this build reads and writes. Bumped on any change to a payload
/// layout; old blobs are refused rather than misread.
pub const FORMAT_VERSION: u16 = 1;

/// Bytes before the payload: magic, version, kind, length.
pub const HEADER_LEN: usize = 12;

/// Bytes after the payload: the CRC.
pub const TRAILER_LEN: usize = 4;

/// Total framing overhead: a payload of n bytes makes a blob of `n + FRAME_OVERHEAD` bytes.
pub const FRAME_OVERHEAD: usize = HEADER_LEN + TRAILER_LEN;

/// What a blob contains; written into the frame so that a checkpoint can never be loaded as a
/// model. New kinds get new numbers; numbers are never reused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u16)]
#[non_exhaustive]
pub enum BlobKind {
    /// One [`LowRankGaussian`] ([`GaussianWire`]).
    LowRankGaussian = 1,
    /// A class-conditional observation model with its PCA ([`ClassModelWire`]).
    ClassModel = 2,
    /// A planner or belief checkpoint.
    Checkpoint = 3,
    /// A scenario description.
    Scenario = 4,
    /// A [`Pca`] projection alone ([`PcaWire`]).
    Pca = 5,
}

impl BlobKind {
    /// The wire value.
    pub fn to_u16(self) -> u16 {
        self as u16
    }

    /// The kind for a wire value, if known.
    pub fn from_u16(v: u16) -> Option<Self> {
        match v {
            1 => Some(Self::LowRankGaussian),
            2 => Some(Self::ClassModel),
            3 => Some(Self::Checkpoint),
            4 => Some(Self::Scenario),
            5 => Some(Self::Pca),
            _ => None,
        }
    }
}

/// Why a blob could not be written or read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum CodecError {
    /// The output buffer cannot hold the frame (or the payload exceeds u32::MAX bytes).
    BufferTooSmall,
    /// The input is shorter than its header, or than the length its header declares.
    Truncated,
    /// The first four bytes are not [`MAGIC`].
    BadMagic,
    /// The version field is not [`FORMAT_VERSION`].
    UnsupportedVersion,
    /// The kind field is not the kind the caller asked for (or not a known kind).
    WrongKind,
    /// The input is longer than its header declares (trailing bytes).
    LengthMismatch,
    /// The CRC does not match.
    BadChecksum,
    /// The payload does not decode as the expected type, or leaves bytes unread.
    Malformed,
    /// The payload decodes but describes an invalid model.
    Invalid(ModelError),
}

impl fmt::Display for CodecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BufferTooSmall => f.write_str("output buffer too small"),
            Self::Truncated => f.write_str("blob truncated"),
            Self::BadMagic => f.write_str("bad magic"),
            Self::UnsupportedVersion => f.write_str("unsupported format version"),
            Self::WrongKind => f.write_str("wrong blob kind"),
            Self::LengthMismatch => f.write_str("blob longer than declared"),
            Self::BadChecksum => f.write_str("CRC mismatch"),
            Self::Malformed => f.write_str("malformed payload"),
            Self::Invalid(e) => write!(f, "invalid model: {e}"),
        }
    }
}

impl core::error::Error for CodecError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::Invalid(e) => Some(e),
            _ => None,
        }
    }
}

impl From<ModelError> for CodecError {
    fn from(e: ModelError) -> Self {
        Self::Invalid(e)
    }
}

/// The CRC-32 lookup table, built at compile time.
const CRC_TABLE: [u32; 256] = crc_table();

/// Builds the byte-wise table of the reflected IEEE 802.3 polynomial 0xEDB88320.
const fn crc_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
}

/// CRC-32 (IEEE 802.3 / zlib / PNG): reflected polynomial 0xEDB88320, initial value and final
/// XOR 0xFFFFFFFF. `crc32(b"123456789") == 0xCBF43926`.
///
/// Detects every single-bit and every burst error up to 32 bits, which is what a frame on a
/// noisy link needs; it is not a defence against deliberate tampering.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = Crc32::new();
    crc.extend(bytes);
    crc.finish()
}

/// A streaming CRC-32, equal to [`crc32`] over the concatenation of everything fed in; for
/// digests of data that is never laid out in one buffer (the firmware's belief digest).
#[derive(Clone, Copy, Debug)]
pub struct Crc32(u32);

impl Default for Crc32 {
    fn default() -> Self {
        Self::new()
    }
}

impl Crc32 {
    /// An empty digest.
    pub const fn new() -> Self {
        Self(0xFFFF_FFFF)
    }

    /// Feeds one byte.
    #[inline]
    pub fn push(&mut self, b: u8) {
        // The index is masked to 0..=255, always within the 256-entry table.
        self.0 = CRC_TABLE[((self.0 ^ u32::from(b)) & 0xFF) as usize] ^ (self.0 >> 8);
    }

    /// Feeds bytes.
    pub fn extend(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.push(b);
        }
    }

    /// The CRC of everything fed so far.
    pub const fn finish(&self) -> u32 {
        self.0 ^ 0xFFFF_FFFF
    }
}

/// Serialises `value` with postcard into a frame of kind `kind` at the start of `buf`; returns
/// the frame length. Bytes of `buf` past the frame are untouched.
///
/// # Errors
/// [`CodecError::BufferTooSmall`] if the frame does not fit (the contents of `buf` are then
/// unspecified); [`CodecError::Malformed`] if serde refuses the value.
pub fn encode<T: Serialize>(
    kind: BlobKind,
    value: &T,
    buf: &mut [u8],
) -> Result<usize, CodecError> {
    let payload_len = {
        let payload_area = buf
            .get_mut(HEADER_LEN..)
            .ok_or(CodecError::BufferTooSmall)?;
        match postcard::to_slice(value, payload_area) {
            Ok(written) => written.len(),
            Err(postcard::Error::SerializeBufferFull) => return Err(CodecError::BufferTooSmall),
            Err(_) => return Err(CodecError::Malformed),
        }
    };
    let declared = u32::try_from(payload_len).map_err(|_| CodecError::BufferTooSmall)?;
    let body_len = HEADER_LEN + payload_len;
    let total = body_len + TRAILER_LEN;
    if buf.len() < total {
        return Err(CodecError::BufferTooSmall);
    }
    let header = buf
        .get_mut(..HEADER_LEN)
        .ok_or(CodecError::BufferTooSmall)?;
    header
        .iter_mut()
        .zip(
            MAGIC
                .iter()
                .chain(&FORMAT_VERSION.to_le_bytes())
                .chain(&kind.to_u16().to_le_bytes())
                .chain(&declared.to_le_bytes()),
        )
        .for_each(|(dst, &src)| *dst = src);
    let crc = crc32(buf.get(..body_len).ok_or(CodecError::BufferTooSmall)?);
    let trailer = buf
        .get_mut(body_len..total)
        .ok_or(CodecError::BufferTooSmall)?;
    trailer.copy_from_slice(&crc.to_le_bytes());
    Ok(total)
}

/// Reads a little-endian u16 at `at`, if in bounds.
fn read_u16(buf: &[u8], at: usize) -> Option<u16> {
    let b = buf.get(at..at.checked_add(2)?)?;
    Some(u16::from_le_bytes(b.try_into().ok()?))
}

/// Reads a little-endian u32 at `at`, if in bounds.
fn read_u32(buf: &[u8], at: usize) -> Option<u32> {
    let b = buf.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(b.try_into().ok()?))
}

/// Checks the frame of `buf` (everything but the payload contents) and returns the payload.
///
/// Exposed so that tools can inspect a blob's frame without knowing its payload type.
///
/// # Errors
/// The frame errors of [`decode`], in the same order.
pub fn check_frame(kind: BlobKind, buf: &[u8]) -> Result<&[u8], CodecError> {
    if buf.len() < HEADER_LEN {
        return Err(CodecError::Truncated);
    }
    if buf.get(..4) != Some(&MAGIC[..]) {
        return Err(CodecError::BadMagic);
    }
    if read_u16(buf, 4) != Some(FORMAT_VERSION) {
        return Err(CodecError::UnsupportedVersion);
    }
    if read_u16(buf, 6) != Some(kind.to_u16()) {
        return Err(CodecError::WrongKind);
    }
    let declared = read_u32(buf, 8).ok_or(CodecError::Truncated)?;
    // On 16-bit targets a huge declared length cannot be present: that is truncation.
    let declared = usize::try_from(declared).map_err(|_| CodecError::Truncated)?;
    let body_len = HEADER_LEN
        .checked_add(declared)
        .ok_or(CodecError::Truncated)?;
    let total = body_len
        .checked_add(TRAILER_LEN)
        .ok_or(CodecError::Truncated)?;
    if buf.len() < total {
        return Err(CodecError::Truncated);
    }
    if buf.len() > total {
        return Err(CodecError::LengthMismatch);
    }
    let body = buf.get(..body_len).ok_or(CodecError::Truncated)?;
    if read_u32(buf, body_len) != Some(crc32(body)) {
        return Err(CodecError::BadChecksum);
    }
    body.get(HEADER_LEN..).ok_or(CodecError::Truncated)
}

/// Checks the frame of `buf` as described in the module docs and decodes its payload as `T`.
///
/// `buf` must be exactly one frame: trailing bytes are an error, so that a blob stored in a
/// larger flash sector must be sliced to its length first (the length is in the header).
///
/// # Errors
/// In order: [`CodecError::Truncated`], [`CodecError::BadMagic`],
/// [`CodecError::UnsupportedVersion`], [`CodecError::WrongKind`], [`CodecError::Truncated`] /
/// [`CodecError::LengthMismatch`], [`CodecError::BadChecksum`], [`CodecError::Malformed`].
pub fn decode<'a, T: Deserialize<'a>>(kind: BlobKind, buf: &'a [u8]) -> Result<T, CodecError> {
    let payload = check_frame(kind, buf)?;
    match postcard::take_from_bytes::<T>(payload) {
        Ok((value, [])) => Ok(value),
        Ok(_) | Err(_) => Err(CodecError::Malformed),
    }
}

/// Copies the active prefix of a fixed array into a `heapless::Vec` of the same capacity.
fn to_vec<const N: usize>(src: &[f32]) -> Vec<f32, N> {
    // `src` never exceeds N here (it is a prefix of an `[f32; N]`); extra entries would be
    // dropped rather than panic (heapless' `FromIterator` panics on overflow, so it is avoided).
    let mut v = Vec::new();
    for &x in src {
        if v.push(x).is_err() {
            break;
        }
    }
    v
}

/// Copies the leading `cols` entries of each of the first `rows` rows into nested vectors.
fn rows_to_vec<const C: usize, const N: usize>(
    rows: &[[f32; C]],
    n_rows: usize,
    cols: usize,
) -> Vec<Vec<f32, C>, N> {
    let mut v = Vec::new();
    for row in rows.iter().take(n_rows) {
        if v.push(to_vec(row.get(..cols).unwrap_or(row))).is_err() {
            break;
        }
    }
    v
}

/// The wire form of a [`LowRankGaussian`]: mean, diagonal, and the factor U row by row (each
/// row has `rank` entries; all rows must have the same length).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaussianWire<const D: usize, const R: usize> {
    /// μ (length `dim`).
    pub mean: Vec<f32, D>,
    /// The diagonal of Σ (length `dim`).
    pub diag: Vec<f32, D>,
    /// U, `dim` rows of `rank` entries.
    pub factor: Vec<Vec<f32, R>, D>,
}

impl<const D: usize, const R: usize> GaussianWire<D, R> {
    /// The wire form of a model (exact: no precomputed quantity is stored, they are rebuilt on
    /// decode).
    pub fn from_model(g: &LowRankGaussian<D, R>) -> Self {
        let rank = g.rank();
        Self {
            mean: to_vec(g.mean()),
            diag: to_vec(g.diag()),
            factor: rows_to_vec(g.factor(), g.dim(), rank),
        }
    }

    /// Rebuilds the model through its checked constructor.
    ///
    /// # Errors
    /// [`ModelError::LengthMismatch`] if the diagonal or factor row count differ from the mean
    /// length or the factor rows differ in length; otherwise the constructor's errors.
    pub fn into_model(&self) -> Result<LowRankGaussian<D, R>, ModelError> {
        let dim = self.mean.len();
        if self.diag.len() != dim || self.factor.len() != dim {
            return Err(ModelError::LengthMismatch);
        }
        let rank = self.factor.first().map_or(0, |row| row.len());
        if self.factor.iter().any(|row| row.len() != rank) {
            return Err(ModelError::LengthMismatch);
        }
        let mut mean = [0.0f32; D];
        let mut diag = [0.0f32; D];
        let mut factor = [[0.0f32; R]; D];
        for (dst, &src) in mean.iter_mut().zip(&self.mean) {
            *dst = src;
        }
        for (dst, &src) in diag.iter_mut().zip(&self.diag) {
            *dst = src;
        }
        for (dst_row, src_row) in factor.iter_mut().zip(&self.factor) {
            for (dst, &src) in dst_row.iter_mut().zip(src_row) {
                *dst = src;
            }
        }
        LowRankGaussian::from_arrays(&mean, &diag, &factor, dim, rank)
    }
}

/// The wire form of a [`Pca`]: the mean and the `dim` component rows (each of length
/// `raw_dim`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PcaWire<const RAW: usize, const D: usize> {
    /// m (length `raw_dim`).
    pub mean: Vec<f32, RAW>,
    /// W, `dim` rows of `raw_dim` entries.
    pub components: Vec<Vec<f32, RAW>, D>,
}

impl<const RAW: usize, const D: usize> PcaWire<RAW, D> {
    /// The wire form of a projection.
    pub fn from_model(p: &Pca<RAW, D>) -> Self {
        let raw_dim = p.raw_dim();
        Self {
            mean: to_vec(p.mean()),
            components: rows_to_vec(p.components(), p.dim(), raw_dim),
        }
    }

    /// Rebuilds the projection through its checked constructor.
    ///
    /// # Errors
    /// [`ModelError::LengthMismatch`] if a component row is not `raw_dim` long; otherwise the
    /// constructor's errors.
    pub fn into_model(&self) -> Result<Pca<RAW, D>, ModelError> {
        let raw_dim = self.mean.len();
        if self.components.iter().any(|row| row.len() != raw_dim) {
            return Err(ModelError::LengthMismatch);
        }
        let mut mean = [0.0f32; RAW];
        let mut comps = [[0.0f32; RAW]; D];
        for (dst, &src) in mean.iter_mut().zip(&self.mean) {
            *dst = src;
        }
        for (dst_row, src_row) in comps.iter_mut().zip(&self.components) {
            for (dst, &src) in dst_row.iter_mut().zip(src_row) {
                *dst = src;
            }
        }
        Pca::from_arrays(&mean, &comps, raw_dim, self.components.len())
    }
}

/// The wire form of the Cuprite-style observation model: a PCA from raw spectra to the model
/// space and one low-rank Gaussian per class (a [`ClassConditional`] with one component per
/// class). Class names are not carried: classes are identified by index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassModelWire<const K: usize, const RAW: usize, const D: usize, const R: usize> {
    /// The projection applied to raw spectra before the class densities.
    pub pca: PcaWire<RAW, D>,
    /// One Gaussian per class, in class order.
    pub classes: Vec<GaussianWire<D, R>, K>,
}

impl<const K: usize, const RAW: usize, const D: usize, const R: usize>
    ClassModelWire<K, RAW, D, R>
{
    /// The wire form of a PCA plus a one-component-per-class model.
    pub fn from_models(pca: &Pca<RAW, D>, classes: &ClassConditional<K, 1, D, R>) -> Self {
        let mut wires = Vec::new();
        for g in classes.classes().iter().filter_map(|m| m.component(0)) {
            // At most K classes, so this never overflows.
            if wires.push(GaussianWire::from_model(g)).is_err() {
                break;
            }
        }
        Self {
            pca: PcaWire::from_model(pca),
            classes: wires,
        }
    }

    /// Rebuilds the PCA and the class model through their checked constructors.
    ///
    /// # Errors
    /// The constructors' errors, and [`ModelError::DimensionMismatch`] if the class dimension
    /// differs from the PCA output dimension.
    pub fn into_models(&self) -> Result<(Pca<RAW, D>, ClassConditional<K, 1, D, R>), ModelError> {
        let pca = self.pca.into_model()?;
        let classes = class_model_from_wires(&self.classes, pca.dim())?;
        Ok((pca, classes))
    }
}

/// A one-component-per-class model from the classes' wire forms, each checked to have
/// dimension `dim`.
///
/// # Errors
/// [`ModelError::DimensionMismatch`] for a class of another dimension, [`ModelError::TooMany`]
/// for more than `K` classes, and the errors of the Gaussian and class-model constructors.
pub fn class_model_from_wires<const K: usize, const D: usize, const R: usize>(
    classes: &[GaussianWire<D, R>],
    dim: usize,
) -> Result<ClassConditional<K, 1, D, R>, ModelError> {
    let mut gaussians: Vec<LowRankGaussian<D, R>, K> = Vec::new();
    for c in classes {
        let g = c.into_model()?;
        if g.dim() != dim {
            return Err(ModelError::DimensionMismatch);
        }
        gaussians.push(g).map_err(|_| ModelError::TooMany)?;
    }
    ClassConditional::from_gaussians(&gaussians)
}

/// Encodes one Gaussian as a [`BlobKind::LowRankGaussian`] frame; returns the frame length.
///
/// # Errors
/// As for [`encode`].
pub fn encode_gaussian<const D: usize, const R: usize>(
    g: &LowRankGaussian<D, R>,
    buf: &mut [u8],
) -> Result<usize, CodecError> {
    encode(BlobKind::LowRankGaussian, &GaussianWire::from_model(g), buf)
}

/// Decodes and validates a [`BlobKind::LowRankGaussian`] frame.
///
/// # Errors
/// As for [`decode`], plus [`CodecError::Invalid`] for a well-formed but invalid model.
pub fn decode_gaussian<const D: usize, const R: usize>(
    buf: &[u8],
) -> Result<LowRankGaussian<D, R>, CodecError> {
    let wire: GaussianWire<D, R> = decode(BlobKind::LowRankGaussian, buf)?;
    Ok(wire.into_model()?)
}

/// Encodes a PCA as a [`BlobKind::Pca`] frame; returns the frame length.
///
/// # Errors
/// As for [`encode`].
pub fn encode_pca<const RAW: usize, const D: usize>(
    p: &Pca<RAW, D>,
    buf: &mut [u8],
) -> Result<usize, CodecError> {
    encode(BlobKind::Pca, &PcaWire::from_model(p), buf)
}

/// Decodes and validates a [`BlobKind::Pca`] frame.
///
/// # Errors
/// As for [`decode_gaussian`].
pub fn decode_pca<const RAW: usize, const D: usize>(buf: &[u8]) -> Result<Pca<RAW, D>, CodecError> {
    let wire: PcaWire<RAW, D> = decode(BlobKind::Pca, buf)?;
    Ok(wire.into_model()?)
}

/// Encodes a PCA plus a one-component-per-class model as a [`BlobKind::ClassModel`] frame.
///
/// # Errors
/// As for [`encode`].
pub fn encode_class_model<const K: usize, const RAW: usize, const D: usize, const R: usize>(
    pca: &Pca<RAW, D>,
    classes: &ClassConditional<K, 1, D, R>,
    buf: &mut [u8],
) -> Result<usize, CodecError> {
    encode(
        BlobKind::ClassModel,
        &ClassModelWire::<K, RAW, D, R>::from_models(pca, classes),
        buf,
    )
}

/// Decodes and validates a [`BlobKind::ClassModel`] frame.
///
/// # Errors
/// As for [`decode_gaussian`].
pub fn decode_class_model<const K: usize, const RAW: usize, const D: usize, const R: usize>(
    buf: &[u8],
) -> Result<(Pca<RAW, D>, ClassConditional<K, 1, D, R>), CodecError> {
    let wire: ClassModelWire<K, RAW, D, R> = decode(BlobKind::ClassModel, buf)?;
    Ok(wire.into_models()?)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn crc_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        assert_eq!(
            crc32(b"The quick brown fox jumps over the lazy dog"),
            0x414F_A339
        );
    }

    #[test]
    fn frame_layout() {
        let mut buf = [0u8; 32];
        let n = encode(BlobKind::Checkpoint, &0x0102_0304u32, &mut buf).unwrap();
        // postcard encodes the u32 as a varint (4 bytes for this value).
        assert_eq!(&buf[..4], b"SHMP");
        assert_eq!(&buf[4..6], &FORMAT_VERSION.to_le_bytes());
        assert_eq!(&buf[6..8], &3u16.to_le_bytes());
        let len = u32::from_le_bytes(buf[8..12].try_into().unwrap()) as usize;
        assert_eq!(n, HEADER_LEN + len + TRAILER_LEN);
        let crc = u32::from_le_bytes(buf[n - 4..n].try_into().unwrap());
        assert_eq!(crc, crc32(&buf[..n - 4]));
        assert_eq!(
            decode::<u32>(BlobKind::Checkpoint, &buf[..n]),
            Ok(0x0102_0304)
        );
        assert_eq!(
            decode::<u32>(BlobKind::Scenario, &buf[..n]),
            Err(CodecError::WrongKind)
        );
        assert_eq!(
            encode(BlobKind::Checkpoint, &0x0102_0304u32, &mut buf[..n - 1]),
            Err(CodecError::BufferTooSmall)
        );
        assert_eq!(
            encode(BlobKind::Checkpoint, &1u32, &mut buf[..5]),
            Err(CodecError::BufferTooSmall)
        );
    }

    #[test]
    fn kinds_roundtrip() {
        for k in [
            BlobKind::LowRankGaussian,
            BlobKind::ClassModel,
            BlobKind::Checkpoint,
            BlobKind::Scenario,
            BlobKind::Pca,
        ] {
            assert_eq!(BlobKind::from_u16(k.to_u16()), Some(k));
        }
        assert_eq!(BlobKind::from_u16(0), None);
        assert_eq!(BlobKind::from_u16(999), None);
    }

    #[test]
    fn payload_must_be_consumed() {
        // A frame holding two u8s decoded as one u8 leaves a byte unread.
        let mut buf = [0u8; 32];
        let n = encode(BlobKind::Scenario, &(7u8, 8u8), &mut buf).unwrap();
        assert_eq!(
            decode::<u8>(BlobKind::Scenario, &buf[..n]),
            Err(CodecError::Malformed)
        );
        assert_eq!(
            decode::<(u8, u8)>(BlobKind::Scenario, &buf[..n]),
            Ok((7, 8))
        );
        assert_eq!(
            decode::<(u8, u8, u8)>(BlobKind::Scenario, &buf[..n]),
            Err(CodecError::Malformed)
        );
    }

    #[test]
    fn a_bare_header_is_checked_field_by_field_before_it_is_called_short() {
        // Exactly a header's bytes: long enough to read the magic, so a wrong one says so.
        let mut h = [0u8; HEADER_LEN];
        assert_eq!(
            check_frame(BlobKind::Checkpoint, &h),
            Err(CodecError::BadMagic)
        );
        h[..4].copy_from_slice(&MAGIC);
        assert_eq!(
            check_frame(BlobKind::Checkpoint, &h),
            Err(CodecError::UnsupportedVersion)
        );
        assert_eq!(
            check_frame(BlobKind::Checkpoint, &h[..HEADER_LEN - 1]),
            Err(CodecError::Truncated)
        );
    }
}
