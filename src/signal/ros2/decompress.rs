//! Chunk decompression done here rather than by the `mcap` crate's chunk
//! reader, so that the records of a compressed chunk are framed and checked by
//! the same code as an uncompressed chunk's (the crate's framing overflows on
//! some malformed record lengths). zstd and lz4 (frame format) with the
//! `compression` feature; without it a compressed chunk is refused by name.

/// Why a compressed chunk cannot be read.
#[derive(Debug, thiserror::Error)]
pub(super) enum ChunkError {
    /// Neither zstd nor lz4.
    #[error("unknown chunk compression `{0}`")]
    Unknown(String),
    /// Built without the `compression` feature.
    #[cfg(not(feature = "compression"))]
    #[error("{0} chunks need spair's `compression` feature")]
    NotBuilt(&'static str),
    /// The compressed stream is broken.
    #[cfg(feature = "compression")]
    #[error("{codec}: {source}")]
    Codec {
        /// zstd or lz4.
        codec: &'static str,
        /// The decoder's error.
        source: std::io::Error,
    },
    /// It decompresses to another size than the chunk declares.
    #[error("decompressed to {got} bytes, the chunk declares {declared}")]
    Size {
        /// Bytes decompressed (at most one more than declared).
        got: usize,
        /// The chunk's uncompressed size.
        declared: u64,
    },
}

/// The records of a chunk compressed with `compression`, exactly `size` bytes
/// (its declared uncompressed size, already bounded by the reader).
pub(super) fn decompress(compression: &str, data: &[u8], size: u64) -> Result<Vec<u8>, ChunkError> {
    let out = match compression {
        "zstd" => zstd(data, size)?,
        "lz4" => lz4(data, size)?,
        other => return Err(ChunkError::Unknown(other.to_string())),
    };
    if out.len() as u64 != size {
        return Err(ChunkError::Size {
            got: out.len(),
            declared: size,
        });
    }
    Ok(out)
}

#[cfg(feature = "compression")]
fn zstd(data: &[u8], size: u64) -> Result<Vec<u8>, ChunkError> {
    // Capacity one byte more than declared, so that a longer stream is seen.
    zstd::bulk::decompress(data, size as usize + 1).map_err(|source| ChunkError::Codec {
        codec: "zstd",
        source,
    })
}

#[cfg(feature = "compression")]
fn lz4(data: &[u8], size: u64) -> Result<Vec<u8>, ChunkError> {
    use std::io::Read;
    let codec = |source| ChunkError::Codec {
        codec: "lz4",
        source,
    };
    let decoder = lz4::Decoder::new(data).map_err(codec)?;
    let mut out = Vec::new();
    // One byte more than declared, so that a longer stream is seen.
    decoder
        .take(size + 1)
        .read_to_end(&mut out)
        .map_err(codec)?;
    Ok(out)
}

#[cfg(not(feature = "compression"))]
fn zstd(_: &[u8], _: u64) -> Result<Vec<u8>, ChunkError> {
    Err(ChunkError::NotBuilt("zstd"))
}

#[cfg(not(feature = "compression"))]
fn lz4(_: &[u8], _: u64) -> Result<Vec<u8>, ChunkError> {
    Err(ChunkError::NotBuilt("lz4"))
}
