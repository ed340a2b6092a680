//! Saving and loading agents: a checked binary file, written atomically.
//!
//! # File format (version 1)
//!
//! | offset | bytes | content |
//! |---|---|---|
//! | 0 | 8 | magic `\x89SARSA\r\n` (the `\r\n` exposes text-mode mangling) |
//! | 8 | 4 | format version, `u32` little-endian: [`FORMAT_VERSION`] |
//! | 12 | 8 | body length in bytes, `u64` little-endian |
//! | 20 | 8 | FNV-1a 64 checksum of the body, `u64` little-endian |
//! | 28 | body length | the body: bincode 2 (`standard()` configuration) of the agent's [`SarsaConfig`], its effective trace cut-off, its number of features and its weights |
//!
//! Loading checks, in order: the magic, the version, the length, the checksum, the decoding (which
//! must use the whole body), the configuration and the weights (count `features · A`, all finite).
//! The first failure is reported as a [`PersistError`]; nothing panics and no partial agent is
//! returned. Episode state (the last decision and the traces) and the frozen flag are not saved: a
//! loaded agent is thawed and between episodes.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use serde::{Deserialize, Serialize};

use crate::codec;
use crate::config::{ConfigError, SarsaConfig};
use crate::SarsaAgent;

/// The file's first eight bytes.
pub const MAGIC: [u8; 8] = *b"\x89SARSA\r\n";
/// The format version this build writes and the only one it reads.
pub const FORMAT_VERSION: u32 = 1;
const HEADER_LEN: usize = 28;

/// Why an agent could not be saved or loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PersistError {
    /// Reading, writing or renaming a file failed.
    #[error("{action} {path}: {source}", path = path.display())]
    Io {
        /// What was being done (`"cannot read"`, `"cannot write"`, ...).
        action: &'static str,
        /// The file concerned.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: io::Error,
    },
    /// The data does not start with [`MAGIC`]: not a saved agent.
    #[error("not a saved sarsa agent (bad magic bytes)")]
    BadMagic,
    /// The file was written in another format version.
    #[error("saved agent has format version {found}, this build reads version {supported}")]
    UnsupportedVersion {
        /// The version in the file.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// The data ends early.
    #[error("saved agent is truncated: {found} bytes where {expected} were expected")]
    Truncated {
        /// Bytes the header announces (or the header's own length).
        expected: u64,
        /// Bytes present.
        found: u64,
    },
    /// Bytes follow the announced body.
    #[error("saved agent has {found} bytes where {expected} were expected")]
    TrailingBytes {
        /// Bytes the header announces.
        expected: u64,
        /// Bytes present.
        found: u64,
    },
    /// The body does not match its checksum: the data is corrupt.
    #[error("saved agent is corrupt: checksum {computed:#018x} where {stored:#018x} was stored")]
    ChecksumMismatch {
        /// The checksum in the header.
        stored: u64,
        /// The checksum of the body read.
        computed: u64,
    },
    /// The body passed its checksum but does not describe a valid agent.
    #[error("saved agent is malformed: {reason}")]
    Malformed {
        /// What is wrong.
        reason: String,
    },
    /// The saved configuration is not valid.
    #[error("saved agent has an invalid configuration: {0}")]
    InvalidConfig(#[from] ConfigError),
}

#[derive(Serialize)]
struct BodyRef<'a> {
    config: &'a SarsaConfig,
    trace_cutoff: f64,
    num_features: u32,
    weights: &'a [f64],
}

#[derive(Deserialize)]
struct Body {
    config: SarsaConfig,
    trace_cutoff: f64,
    num_features: u32,
    weights: Vec<f64>,
}

impl SarsaAgent {
    /// The agent in the [file format](crate::persist) (header, then configuration and weights).
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let body = codec::encode(&BodyRef {
            config: &self.config,
            trace_cutoff: self.trace_cutoff,
            num_features: u32::try_from(self.num_features())
                .expect("the table never exceeds max_features (a u32)"),
            weights: &self.weights,
        });
        let mut out = Vec::with_capacity(HEADER_LEN + body.len());
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(&fnv1a64(&body).to_le_bytes());
        out.extend_from_slice(&body);
        out
    }

    /// Reads an agent written by [`to_bytes`](Self::to_bytes) or [`save`](Self::save).
    ///
    /// ```
    /// use sarsa::{PersistError, SarsaAgent, SarsaConfig};
    /// let agent = SarsaAgent::new(SarsaConfig::new(4)).unwrap();
    /// let bytes = agent.to_bytes();
    /// assert_eq!(SarsaAgent::from_bytes(&bytes)?.config(), agent.config());
    /// assert!(matches!(
    ///     SarsaAgent::from_bytes(&bytes[..bytes.len() - 1]),
    ///     Err(PersistError::Truncated { .. })
    /// ));
    /// # Ok::<(), PersistError>(())
    /// ```
    ///
    /// # Errors
    /// Any [`PersistError`] but `Io`, for the first check that fails (see the [format](crate::persist)).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, PersistError> {
        let found = bytes.len() as u64;
        let magic_len = bytes.len().min(MAGIC.len());
        if bytes[..magic_len] != MAGIC[..magic_len] {
            return Err(PersistError::BadMagic);
        }
        if bytes.len() < HEADER_LEN {
            return Err(PersistError::Truncated {
                expected: HEADER_LEN as u64,
                found,
            });
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(PersistError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let body_len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
        let stored = u64::from_le_bytes(bytes[20..28].try_into().expect("8 bytes"));
        let expected = (HEADER_LEN as u64).saturating_add(body_len);
        if found < expected {
            return Err(PersistError::Truncated { expected, found });
        }
        if found > expected {
            return Err(PersistError::TrailingBytes { expected, found });
        }
        let body = &bytes[HEADER_LEN..];
        let computed = fnv1a64(body);
        if computed != stored {
            return Err(PersistError::ChecksumMismatch { stored, computed });
        }
        let body: Body =
            codec::decode(body).map_err(|reason| PersistError::Malformed { reason })?;
        body.into_agent()
    }

    /// Writes the agent to `path` atomically: to a new temporary file in the same directory, flushed
    /// to disk, then renamed over `path`. A reader sees the old file or the new one, never a mix.
    ///
    /// # Errors
    /// [`PersistError::Io`] if the temporary file cannot be written or renamed (it is then removed).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), PersistError> {
        write_atomic(path.as_ref(), &self.to_bytes())
    }

    /// Reads an agent saved by [`save`](Self::save).
    ///
    /// ```
    /// use sarsa::{SarsaAgent, SarsaConfig};
    /// let dir = tempfile::tempdir().unwrap();
    /// let path = dir.path().join("agent.sarsa");
    /// let agent = SarsaAgent::new(SarsaConfig::new(3)).unwrap();
    /// agent.save(&path)?;
    /// let loaded = SarsaAgent::load(&path)?;
    /// assert_eq!(loaded.weights(), agent.weights());
    /// # Ok::<(), sarsa::PersistError>(())
    /// ```
    ///
    /// # Errors
    /// [`PersistError::Io`] if the file cannot be read, else as [`from_bytes`](Self::from_bytes).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, PersistError> {
        let path = path.as_ref();
        let bytes = fs::read(path).map_err(|source| PersistError::Io {
            action: "cannot read",
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes)
    }
}

impl Body {
    fn into_agent(self) -> Result<SarsaAgent, PersistError> {
        let malformed = |reason: String| Err(PersistError::Malformed { reason });
        self.config.validate()?;
        if self.num_features > self.config.max_features {
            return malformed(format!(
                "{} features exceed max_features = {}",
                self.num_features, self.config.max_features
            ));
        }
        let expected = self.num_features as u64 * u64::from(self.config.num_actions);
        if self.weights.len() as u64 != expected {
            return malformed(format!(
                "{} weights where {} features of {} actions need {expected}",
                self.weights.len(),
                self.num_features,
                self.config.num_actions
            ));
        }
        if let Some(i) = self.weights.iter().position(|w| !w.is_finite()) {
            return malformed(format!("weight {i} is {}", self.weights[i]));
        }
        if !(self.trace_cutoff.is_finite() && self.trace_cutoff >= self.config.trace_cutoff) {
            return malformed(format!(
                "trace cut-off {} is below the configured {}",
                self.trace_cutoff, self.config.trace_cutoff
            ));
        }
        Ok(SarsaAgent::from_parts(
            self.config,
            self.weights,
            self.trace_cutoff,
        ))
    }
}

/// FNV-1a, 64 bits, over `bytes`.
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PersistError> {
    static COUNTER: AtomicU32 = AtomicU32::new(0);
    let io_err = |action, path: &Path| {
        let path = path.to_path_buf();
        move |source| PersistError::Io {
            action,
            path,
            source,
        }
    };
    let name = path.file_name().ok_or_else(|| {
        io_err("cannot write", path)(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the path has no file name",
        ))
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let (tmp, mut file) = loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(
            ".{}.{}-{n}.tmp",
            name.to_string_lossy(),
            std::process::id()
        ));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => break (tmp, file),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(io_err("cannot create", &tmp)(e)),
        }
    };
    let written = file
        .write_all(bytes)
        .and_then(|()| file.sync_all())
        .map_err(io_err("cannot write", &tmp));
    drop(file);
    let renamed =
        written.and_then(|()| fs::rename(&tmp, path).map_err(io_err("cannot rename onto", path)));
    if renamed.is_err() {
        let _ = fs::remove_file(&tmp);
        return renamed;
    }
    // Make the rename itself durable where directories can be synced; a failure here loses nothing.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A well-framed file (right magic, version, length, checksum) around any body.
    fn framed(
        config: &SarsaConfig,
        trace_cutoff: f64,
        num_features: u32,
        weights: &[f64],
    ) -> Vec<u8> {
        let body = codec::encode(&BodyRef {
            config,
            trace_cutoff,
            num_features,
            weights,
        });
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(&fnv1a64(&body).to_le_bytes());
        out.extend_from_slice(&body);
        out
    }

    #[test]
    fn checksummed_but_invalid_bodies_are_refused() {
        let ok = SarsaConfig::new(2);
        let err = |bytes: Vec<u8>| SarsaAgent::from_bytes(&bytes).unwrap_err().to_string();
        assert!(SarsaAgent::from_bytes(&framed(&ok, 0.01, 2, &[1.0, 2.0, 3.0, 4.0])).is_ok());
        let cases = [
            (
                framed(&ok, 0.01, 2, &[1.0, 2.0, 3.0]),
                "saved agent is malformed: 3 weights where 2 features of 2 actions need 4",
            ),
            (
                framed(&ok, 0.01, 1, &[1.0, f64::NAN]),
                "saved agent is malformed: weight 1 is NaN",
            ),
            (
                framed(&ok, 0.001, 0, &[]),
                "saved agent is malformed: trace cut-off 0.001 is below the configured 0.01",
            ),
            (
                framed(
                    &SarsaConfig {
                        max_features: 1,
                        ..ok
                    },
                    0.01,
                    2,
                    &[0.0; 4],
                ),
                "saved agent is malformed: 2 features exceed max_features = 1",
            ),
            (
                framed(&SarsaConfig { alpha: 2.0, ..ok }, 0.01, 0, &[]),
                "saved agent has an invalid configuration: alpha = 2 is outside [0, 1]",
            ),
        ];
        for (bytes, message) in cases {
            assert_eq!(err(bytes), message);
        }
        // A weight count of u64::MAX with no weights behind it: an error, not an allocation.
        let mut body = codec::encode(&BodyRef {
            config: &ok,
            trace_cutoff: 0.01,
            num_features: 0,
            weights: &[],
        });
        assert_eq!(body.pop(), Some(0));
        body.push(253);
        body.extend_from_slice(&u64::MAX.to_le_bytes());
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(body.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&fnv1a64(&body).to_le_bytes());
        bytes.extend_from_slice(&body);
        assert!(err(bytes).starts_with("saved agent is malformed: "));
        // A body that bincode cannot read, with a valid checksum.
        let body = [0xffu8; 5];
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&5u64.to_le_bytes());
        bytes.extend_from_slice(&fnv1a64(&body).to_le_bytes());
        bytes.extend_from_slice(&body);
        assert!(err(bytes).starts_with("saved agent is malformed: "));
    }

    #[test]
    fn fnv1a64_reference_values() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
