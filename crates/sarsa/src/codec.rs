//! The one place that names bincode: serde values to and from bytes.
//!
//! bincode 2 with its `standard()` configuration (little-endian, variable-length integers, `f64` as
//! its 8 IEEE bytes). bincode is pinned to 2 in the workspace: 3.0.0 on crates.io is a
//! `compile_error!` tombstone.

use serde::de::DeserializeOwned;
use serde::Serialize;

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

/// Encodes `value`.
///
/// # Panics
/// Never for the crate's own types: bincode fails only on serde features they do not use
/// (sequences of unknown length, `deserialize_any`).
pub(crate) fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(value, config()).expect("plain structs always encode")
}

/// Decodes a `T` that must fill `bytes` exactly; the error is bincode's message.
pub(crate) fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    let (value, used) =
        bincode::serde::decode_from_slice::<T, _>(bytes, config()).map_err(|e| e.to_string())?;
    if used != bytes.len() {
        return Err(format!(
            "{} bytes left over after the agent",
            bytes.len() - used
        ));
    }
    Ok(value)
}
