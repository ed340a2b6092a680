//! The one place that names bincode in the CLI, and the checked, atomically written
//! container of its files (weights and checkpoints).
//!
//! | offset | bytes | content |
//! |---|---|---|
//! | 0 | 8 | magic (`\x89DRBWTS\n` for weights, `\x89DRBCKP\n` for checkpoints) |
//! | 8 | 4 | format version, `u32` little-endian |
//! | 12 | 8 | body length, `u64` little-endian |
//! | 20 | 8 | FNV-1a 64 checksum of the body |
//! | 28 | … | body: bincode 2 (`standard()`) of the serde value |
//!
//! bincode is pinned to 2 in the workspace: 3.0.0 on crates.io is a `compile_error!`
//! tombstone.

use serde::de::DeserializeOwned;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// Magic of a weights file.
pub const WEIGHTS_MAGIC: [u8; 8] = *b"\x89DRBWTS\n";
/// Magic of a checkpoint file.
pub const CHECKPOINT_MAGIC: [u8; 8] = *b"\x89DRBCKP\n";
/// The format version written and read.
pub const VERSION: u32 = 1;
const HEADER: usize = 28;

/// Why a file could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The operating system refused.
    #[error("{action} {path}: {source}")]
    Io {
        /// What was being done.
        action: &'static str,
        /// The file.
        path: String,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// Not a file of the expected kind.
    #[error("{path}: not a {kind} file (bad magic bytes)")]
    BadMagic {
        /// The file.
        path: String,
        /// `weights` or `checkpoint`.
        kind: &'static str,
    },
    /// Written by another format version.
    #[error("{path}: format version {found}, this build reads version {VERSION}")]
    Version {
        /// The file.
        path: String,
        /// The version found.
        found: u32,
    },
    /// Shorter or longer than its header says.
    #[error("{path}: truncated or padded ({found} bytes of body, header says {expected})")]
    Length {
        /// The file.
        path: String,
        /// Bytes the header announces.
        expected: u64,
        /// Bytes present.
        found: u64,
    },
    /// The checksum does not match: the file is corrupt.
    #[error("{path}: corrupt (checksum mismatch)")]
    Checksum {
        /// The file.
        path: String,
    },
    /// The body does not decode.
    #[error("{path}: malformed content: {reason}")]
    Malformed {
        /// The file.
        path: String,
        /// The decoder's message.
        reason: String,
    },
}

/// FNV-1a, 64 bits.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn kind(magic: &[u8; 8]) -> &'static str {
    if *magic == WEIGHTS_MAGIC {
        "weights"
    } else {
        "checkpoint"
    }
}

/// Serialises `value` into the container.
pub fn to_bytes<T: Serialize>(magic: &[u8; 8], value: &T) -> Vec<u8> {
    let body = bincode::serde::encode_to_vec(value, bincode::config::standard())
        .expect("plain structs always encode");
    let mut out = Vec::with_capacity(HEADER + body.len());
    out.extend_from_slice(magic);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a64(&body).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

/// Checks and decodes a container.
pub fn from_bytes<T: DeserializeOwned>(
    magic: &[u8; 8],
    bytes: &[u8],
    path: &Path,
) -> Result<T, StoreError> {
    let p = || path.display().to_string();
    if bytes.len() < 8 || bytes[..8] != magic[..] {
        return Err(StoreError::BadMagic {
            path: p(),
            kind: kind(magic),
        });
    }
    if bytes.len() < HEADER {
        return Err(StoreError::Length {
            path: p(),
            expected: HEADER as u64,
            found: bytes.len() as u64,
        });
    }
    let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().expect("8 header bytes"));
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 header bytes"));
    if version != VERSION {
        return Err(StoreError::Version {
            path: p(),
            found: version,
        });
    }
    let len = u64_at(12);
    let sum = u64_at(20);
    let body = &bytes[HEADER..];
    if body.len() as u64 != len {
        return Err(StoreError::Length {
            path: p(),
            expected: len,
            found: body.len() as u64,
        });
    }
    if fnv1a64(body) != sum {
        return Err(StoreError::Checksum { path: p() });
    }
    let (value, used) =
        bincode::serde::decode_from_slice::<T, _>(body, bincode::config::standard()).map_err(
            |e| StoreError::Malformed {
                path: p(),
                reason: e.to_string(),
            },
        )?;
    if used != body.len() {
        return Err(StoreError::Malformed {
            path: p(),
            reason: format!("{} bytes left over", body.len() - used),
        });
    }
    Ok(value)
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed to
/// disk, then renamed over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    let io = |action: &'static str, source: std::io::Error| StoreError::Io {
        action,
        path: path.display().to_string(),
        source,
    };
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map_or("file".into(), |n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let mut f =
        std::fs::File::create(&tmp).map_err(|e| io("cannot create a temporary file for", e))?;
    f.write_all(bytes).map_err(|e| io("cannot write", e))?;
    f.sync_all().map_err(|e| io("cannot flush", e))?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io("cannot rename into place", e)
    })
}

/// Saves a value to a container file, atomically.
pub fn save<T: Serialize>(magic: &[u8; 8], value: &T, path: &Path) -> Result<(), StoreError> {
    write_atomic(path, &to_bytes(magic, value))
}

/// Loads a value from a container file.
pub fn load<T: DeserializeOwned>(magic: &[u8; 8], path: &Path) -> Result<T, StoreError> {
    let bytes = std::fs::read(path).map_err(|source| StoreError::Io {
        action: "cannot read",
        path: path.display().to_string(),
        source,
    })?;
    from_bytes(magic, &bytes, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_truncation_and_bit_flip_is_refused() {
        let v: (u32, Vec<f64>, String) = (7, vec![1.5, -2.0], "x".into());
        let bytes = to_bytes(&WEIGHTS_MAGIC, &v);
        let p = Path::new("t");
        let back: (u32, Vec<f64>, String) = from_bytes(&WEIGHTS_MAGIC, &bytes, p).unwrap();
        assert_eq!(back, v);
        for n in 0..bytes.len() {
            assert!(
                from_bytes::<(u32, Vec<f64>, String)>(&WEIGHTS_MAGIC, &bytes[..n], p).is_err(),
                "{n}"
            );
        }
        for i in 0..bytes.len() {
            for bit in 0..8 {
                let mut b = bytes.clone();
                b[i] ^= 1 << bit;
                assert!(
                    from_bytes::<(u32, Vec<f64>, String)>(&WEIGHTS_MAGIC, &b, p).is_err(),
                    "{i}:{bit}"
                );
            }
        }
        assert!(matches!(
            from_bytes::<(u32, Vec<f64>, String)>(&CHECKPOINT_MAGIC, &bytes, p),
            Err(StoreError::BadMagic { .. })
        ));
    }

    #[test]
    fn atomic_write_replaces_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("w.bin");
        save(&WEIGHTS_MAGIC, &1u32, &f).unwrap();
        save(&WEIGHTS_MAGIC, &2u32, &f).unwrap();
        assert_eq!(load::<u32>(&WEIGHTS_MAGIC, &f).unwrap(), 2);
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary left"
        );
        assert!(matches!(
            load::<u32>(&WEIGHTS_MAGIC, &dir.path().join("none")),
            Err(StoreError::Io { .. })
        ));
    }
}
