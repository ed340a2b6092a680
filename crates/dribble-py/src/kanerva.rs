//! [`Kanerva`]: a Kanerva coder (crate `kanerva`) as the Python `KanervaCoder` offers it:
//! bounds per variable (a range, or a period for a variable that wraps), prototypes placed
//! from a seed or at given states, one point or a batch, visits and adaptation, saved and
//! loaded as a checked container.

use checked_file::{FileError, Format};
use kanerva::{
    Activation, AdaptConfig, AdaptReport, Dimension, EncodeBuffer, KanervaCoder, KanervaError,
    Norm, Search,
};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The container of a saved [`Kanerva`] (`KanervaCoder.save`, pickling).
pub const KANERVA: Format = Format::new(*b"\x89DRBKAN\n", 1, "Kanerva coder file");

/// Why a coder could not be built, or an input could not be encoded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum KanervaPyError {
    /// A bad input value or shape.
    #[error("{0}")]
    Input(String),
    /// A bad configuration.
    #[error("{0}")]
    Config(String),
    /// A damaged or foreign saved coder.
    #[error("{0}")]
    File(#[from] FileError),
}

/// How a coder is set up: one bound pair per variable, the activation and the options.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// Lower bound of each variable (the origin of a periodic one).
    pub low: Vec<f64>,
    /// Upper bound of each variable (`low + period` for a periodic one).
    pub high: Vec<f64>,
    /// Per variable, whether it wraps around with period `high − low`.
    pub wrap: Vec<bool>,
    /// The number of prototypes.
    pub prototypes: usize,
    /// Radius or `k` nearest.
    pub activation: Activation,
    /// The distance.
    pub norm: Norm,
    /// The search method (the speed only, never the answer).
    pub search: Search,
    /// Recent states remembered by `visit` for `adapt`.
    pub state_memory: u32,
}

impl Spec {
    fn dimensions(&self) -> Result<Vec<Dimension>, KanervaPyError> {
        let d = self.low.len();
        if self.high.len() != d || self.wrap.len() != d {
            return Err(KanervaPyError::Config(format!(
                "low, high and wrap must have one entry per variable: got {}, {} and {}",
                d,
                self.high.len(),
                self.wrap.len()
            )));
        }
        Ok((0..d)
            .map(|i| {
                let (lo, hi) = (self.low[i], self.high[i]);
                if self.wrap[i] {
                    Dimension::periodic(lo, hi - lo)
                } else {
                    Dimension::range(lo, hi)
                }
            })
            .collect())
    }

    fn builder(&self) -> Result<kanerva::Builder, KanervaPyError> {
        let dims = self.dimensions()?;
        Ok(
            KanervaCoder::builder(&dims, self.prototypes, self.activation)
                .norm(self.norm)
                .search(self.search)
                .state_memory(self.state_memory),
        )
    }
}

#[derive(Serialize, Deserialize)]
struct Saved {
    coder: KanervaCoder,
    seed: Option<u64>,
}

/// A Kanerva coder and its encode buffer.
#[derive(Debug, Clone)]
pub struct Kanerva {
    coder: KanervaCoder,
    seed: Option<u64>,
    buf: EncodeBuffer,
}

fn config_err(e: KanervaError) -> KanervaPyError {
    KanervaPyError::Config(e.to_string())
}

fn input_err(e: &KanervaError, row: Option<usize>) -> KanervaPyError {
    let at = row.map_or(String::new(), |r| format!("row {r}: "));
    let msg = match e {
        KanervaError::NonFinite { index } => format!("value {index} is not finite"),
        other => other.to_string(),
    };
    KanervaPyError::Input(format!("{at}{msg}"))
}

impl Kanerva {
    /// Prototypes placed uniformly in the unit cube from `Pcg64Mcg::seed_from_u64(seed)`, as
    /// `kanerva::Builder::uniform` draws them: the same seed gives the same coder as the
    /// crate's with that generator.
    ///
    /// # Errors
    /// A bad bound, count, radius or `k` (the message names it).
    pub fn uniform(spec: &Spec, seed: u64) -> Result<Self, KanervaPyError> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let coder = spec.builder()?.uniform(&mut rng).map_err(config_err)?;
        Ok(Self::wrap(coder, Some(seed)))
    }

    /// Prototype `i` at the state `states[i · dims .. (i + 1) · dims]` (in the variables'
    /// units; the number of prototypes is `states.len() / dims`).
    ///
    /// # Errors
    /// A bad configuration, a ragged or non-finite state list.
    pub fn at_states(spec: &Spec, states: &[f64]) -> Result<Self, KanervaPyError> {
        let d = spec.low.len().max(1);
        if !states.len().is_multiple_of(d) {
            return Err(KanervaPyError::Config(format!(
                "states must be rows of {d} values, got {} values",
                states.len()
            )));
        }
        let spec = Spec {
            prototypes: states.len() / d,
            ..spec.clone()
        };
        let coder = spec.builder()?.at_states(states).map_err(|e| match e {
            KanervaError::NonFinite { index } => KanervaPyError::Config(format!(
                "states: row {}, value {} is not finite",
                index / d,
                index % d
            )),
            e => config_err(e),
        })?;
        Ok(Self::wrap(coder, None))
    }

    fn wrap(coder: KanervaCoder, seed: Option<u64>) -> Self {
        Self {
            coder,
            seed,
            buf: EncodeBuffer::new(),
        }
    }

    /// The underlying coder.
    #[must_use]
    pub fn coder(&self) -> &KanervaCoder {
        &self.coder
    }

    /// The placement seed (`None` for prototypes placed at given states).
    #[must_use]
    pub fn seed(&self) -> Option<u64> {
        self.seed
    }

    /// Values per point.
    #[must_use]
    pub fn dims(&self) -> usize {
        self.coder.dimensions().len()
    }

    /// The number of prototypes: feature indices are below it.
    #[must_use]
    pub fn num_prototypes(&self) -> usize {
        self.coder.num_prototypes()
    }

    /// The active prototypes of one point, ascending.
    ///
    /// # Errors
    /// A NaN or infinite value, or a point of the wrong length.
    pub fn indices(&mut self, x: &[f64]) -> Result<&[u32], KanervaPyError> {
        self.coder
            .encode(x, &mut self.buf)
            .map_err(|e| input_err(&e, None))
    }

    /// The active prototypes of `xs` (rows of [`dims`](Self::dims) values), appended to
    /// `out` row after row; `offsets` gets `n + 1` entries, row `r` being
    /// `out[offsets[r]..offsets[r + 1]]`. With `visit`, each row is also a visit. On an error
    /// nothing is appended (and, with `visit`, the rows before the failing one count).
    ///
    /// # Errors
    /// The first bad row, named.
    pub fn batch(
        &mut self,
        xs: &[f64],
        visit: bool,
        out: &mut Vec<u32>,
        offsets: &mut Vec<u64>,
    ) -> Result<(), KanervaPyError> {
        let d = self.dims();
        if !xs.len().is_multiple_of(d) {
            return Err(KanervaPyError::Input(format!(
                "a batch needs rows of {d} values, got {} values",
                xs.len()
            )));
        }
        let (start, start_off) = (out.len(), offsets.len());
        offsets.push(out.len() as u64);
        for (r, x) in xs.chunks_exact(d).enumerate() {
            let got = if visit {
                self.coder.visit(x, &mut self.buf)
            } else {
                self.coder.encode(x, &mut self.buf)
            };
            match got {
                Ok(a) => out.extend_from_slice(a),
                Err(e) => {
                    out.truncate(start);
                    offsets.truncate(start_off);
                    return Err(input_err(&e, Some(r)));
                }
            }
            offsets.push(out.len() as u64);
        }
        Ok(())
    }

    /// Encodes `x`, counts a visit of each active prototype and remembers the state.
    ///
    /// # Errors
    /// As [`indices`](Self::indices); nothing is counted then.
    pub fn visit(&mut self, x: &[f64]) -> Result<&[u32], KanervaPyError> {
        self.coder
            .visit(x, &mut self.buf)
            .map_err(|e| input_err(&e, None))
    }

    /// Counts a visit of each prototype in `active`.
    ///
    /// # Errors
    /// An index not below the number of prototypes (nothing is counted).
    pub fn record_visits(&mut self, active: &[u32]) -> Result<(), KanervaPyError> {
        self.coder
            .record_visits(active)
            .map_err(|e| KanervaPyError::Input(e.to_string()))
    }

    /// Zero visit counts, no remembered state.
    pub fn reset_visits(&mut self) {
        self.coder.reset_visits();
    }

    /// One adaptation step (`kanerva::KanervaCoder::adapt`) drawing from
    /// `Pcg64Mcg::seed_from_u64(seed)`.
    ///
    /// # Errors
    /// A setting out of range (the coder is unchanged).
    pub fn adapt(
        &mut self,
        config: &AdaptConfig,
        seed: u64,
    ) -> Result<AdaptReport, KanervaPyError> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        self.coder.adapt(config, &mut rng).map_err(config_err)
    }

    /// The coder as bytes (a checked container: magic, version, checksum).
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        KANERVA.encode(&Saved {
            coder: self.coder.clone(),
            seed: self.seed,
        })
    }

    /// A coder from [`to_bytes`](Self::to_bytes); the crate checks everything it loads.
    ///
    /// # Errors
    /// Damaged, inconsistent or foreign bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, KanervaPyError> {
        let s: Saved = KANERVA.decode(bytes)?;
        Ok(Self::wrap(s.coder, s.seed))
    }

    /// Writes the coder to `path`, atomically.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn save(&self, path: &std::path::Path) -> Result<(), KanervaPyError> {
        checked_file::write_atomic(path, &self.to_bytes())
            .map_err(|e| KanervaPyError::File(e.at(path)))
    }
}

/// The activation from the Python arguments: `k` (the k nearest), `radius` (all within
/// it), or both (the k nearest within the radius).
///
/// # Errors
/// Neither given.
pub fn activation_of(k: Option<u32>, radius: Option<f64>) -> Result<Activation, KanervaPyError> {
    match (k, radius) {
        (Some(k), None) => Ok(Activation::Nearest { k }),
        (None, Some(radius)) => Ok(Activation::Radius { radius }),
        (Some(k), Some(radius)) => Ok(Activation::NearestWithin { k, radius }),
        (None, None) => Err(KanervaPyError::Config(
            "give k (the k nearest prototypes), radius, or both (the k nearest within the radius)"
                .into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(activation: Activation) -> Spec {
        Spec {
            low: vec![-1.0, 0.0, 0.0],
            high: vec![1.0, 360.0, 28.3],
            wrap: vec![false, true, false],
            prototypes: 300,
            activation,
            norm: Norm::LInf,
            search: Search::Auto,
            state_memory: 64,
        }
    }

    #[test]
    fn same_seed_same_coder_as_the_crate() {
        let s = spec(Activation::Nearest { k: 7 });
        let mut ours = Kanerva::uniform(&s, 11).unwrap();
        let dims = [
            Dimension::range(-1.0, 1.0),
            Dimension::periodic(0.0, 360.0),
            Dimension::range(0.0, 28.3),
        ];
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        let theirs = KanervaCoder::builder(&dims, 300, Activation::Nearest { k: 7 })
            .state_memory(64)
            .uniform(&mut rng)
            .unwrap();
        assert_eq!(ours.coder(), &theirs);
        let mut buf = EncodeBuffer::new();
        for x in [[0.3, 350.0, 4.0], [-2.0, -10.0, 40.0], [1.0, 0.0, 0.0]] {
            let want = theirs.encode(&x, &mut buf).unwrap().to_vec();
            assert_eq!(ours.indices(&x).unwrap(), &want[..]);
        }
        assert_ne!(Kanerva::uniform(&s, 12).unwrap().coder(), &theirs);
    }

    /// The values `tests/test_kanerva.py::test_the_seed_gives_the_rust_crates_prototypes`
    /// pins from Python, here from the crate alone.
    #[test]
    fn the_pins_of_the_python_suite_come_from_the_crate() {
        let dims = [Dimension::range(0.0, 1.0), Dimension::range(0.0, 1.0)];
        let mut rng = Pcg64Mcg::seed_from_u64(42);
        let c = KanervaCoder::builder(&dims, 64, Activation::Nearest { k: 3 })
            .uniform(&mut rng)
            .unwrap();
        assert_eq!(
            c.prototype_unit(0).unwrap(),
            &[0.261_545_96_f32, 0.946_265_1]
        );
        assert_eq!(
            c.prototype_unit(63).unwrap(),
            &[0.248_539_33_f32, 0.558_730_4]
        );
        let mut buf = EncodeBuffer::new();
        assert_eq!(c.encode(&[0.5, 0.5], &mut buf).unwrap(), &[12, 14, 37]);
    }

    #[test]
    fn batches_name_rows_and_append_nothing_on_error() {
        let mut k = Kanerva::uniform(&spec(Activation::Radius { radius: 0.2 }), 1).unwrap();
        let (mut out, mut off) = (Vec::new(), Vec::new());
        k.batch(
            &[0.0, 10.0, 3.0, 0.5, 200.0, 9.0],
            false,
            &mut out,
            &mut off,
        )
        .unwrap();
        assert_eq!(off.len(), 3);
        assert_eq!(off[2] as usize, out.len());
        let first = k.indices(&[0.0, 10.0, 3.0]).unwrap().to_vec();
        assert_eq!(&out[..off[1] as usize], &first[..]);
        let n = out.len();
        let e = k
            .batch(
                &[0.0, 1.0, 2.0, 0.0, f64::NAN, 2.0],
                true,
                &mut out,
                &mut off,
            )
            .unwrap_err();
        assert_eq!(e.to_string(), "row 1: value 1 is not finite");
        assert_eq!((out.len(), off.len()), (n, 3));
        assert!(k.batch(&[0.0; 4], false, &mut out, &mut off).is_err());
        assert!(k.indices(&[0.0, 1.0]).is_err());
    }

    #[test]
    fn bad_configurations_are_errors() {
        let mut s = spec(Activation::Nearest { k: 0 });
        assert!(Kanerva::uniform(&s, 0).is_err());
        s.activation = Activation::Radius { radius: -1.0 };
        assert!(Kanerva::uniform(&s, 0).is_err());
        s.activation = Activation::Nearest { k: 3 };
        s.high[0] = -1.0;
        let e = Kanerva::uniform(&s, 0).unwrap_err().to_string();
        assert!(e.contains("dimension 0"), "{e}");
        s.high.pop();
        assert!(Kanerva::uniform(&s, 0).is_err());
        assert!(activation_of(None, None).is_err());
        assert_eq!(
            activation_of(Some(2), Some(0.1)).unwrap(),
            Activation::NearestWithin { k: 2, radius: 0.1 }
        );
        let ok = spec(Activation::Nearest { k: 1 });
        let e = Kanerva::at_states(&ok, &[0.0, 1.0, f64::NAN, 0.0, 1.0, 2.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 0, value 2"), "{e}");
        assert!(Kanerva::at_states(&ok, &[0.0, 1.0]).is_err());
    }

    #[test]
    fn bytes_round_trip_and_damage_is_refused() {
        let mut k = Kanerva::uniform(&spec(Activation::Nearest { k: 5 }), 3).unwrap();
        k.visit(&[0.0, 1.0, 2.0]).unwrap();
        let bytes = k.to_bytes();
        let back = Kanerva::from_bytes(&bytes).unwrap();
        assert_eq!(back.coder(), k.coder());
        assert_eq!(back.seed(), Some(3));
        let mut bad = bytes.clone();
        let last = bad.len() - 1;
        bad[last] ^= 1;
        assert!(Kanerva::from_bytes(&bad).is_err());
        assert!(Kanerva::from_bytes(b"junk").is_err());
    }
}
