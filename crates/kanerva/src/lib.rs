//! Kanerva coding (sparse distributed memory features): a fixed set of prototype points, and for each state the
//! short, sorted list of the prototypes near it, as binary feature indices for a linear learner.
//!
//! A tile coder's memory grows exponentially with the number of variables it tiles jointly; a
//! [`KanervaCoder`]'s is its number of prototypes, fixed in advance whatever the number of variables. Each
//! variable is a [`Dimension`], scaled into the unit interval by its range (clamped) or wrapped by its period
//! (angles: the distance runs along the circle). A state activates
//!
//! * every prototype within a radius ([`Activation::Radius`]; [`Norm::LInf`] by default, or
//!   [`Norm::L1`] / [`Norm::L2`]), or the single nearest prototype when none is that close, so that no state
//!   ever activates zero features; or
//! * its `k` nearest prototypes ([`Activation::Nearest`]), ties broken toward the lower index.
//!
//! Indices come out ascending. Prototypes are placed uniformly at random from a generator the caller passes
//! ([`Builder::uniform`]) or at given states ([`Builder::at_states`]); [`KanervaCoder::visit`] counts visits
//! and remembers recent states, and [`KanervaCoder::adapt`] moves rarely visited prototypes to poorly covered
//! states and next to densely visited ones ([`AdaptConfig`] documents the rule).
//!
//! The search for the active prototypes ([`Search`]) is a struct-of-arrays scan of 16 prototypes at a time, a
//! window over prototypes sorted by one coordinate, or a k-d tree with block leaves; every one returns exactly
//! the plain scan's answer ([`KanervaCoder::encode_plain`]), bit for bit, ties included.
//!
//! Bad input is an error, never a panic: a NaN or infinite state component, a state of the wrong length, zero
//! prototypes, `k` above the number of prototypes, a radius or range that is not positive ([`KanervaError`]).
//! The coder saves and loads with serde (configuration, prototypes, visit counts, remembered states), checking
//! everything it loads; its `Debug` is a summary, not thousands of coordinates.
//!
//! # Example
//!
//! Five variables (three angles, a distance, a speed), 2,000 prototypes, the 10 nearest active:
//!
//! ```
//! use kanerva::{Activation, Dimension, EncodeBuffer, KanervaCoder, KanervaError};
//! use rand::SeedableRng;
//!
//! let dims = [
//!     Dimension::periodic(0.0, 360.0),
//!     Dimension::periodic(0.0, 360.0),
//!     Dimension::periodic(0.0, 360.0),
//!     Dimension::range(0.0, 28.3),
//!     Dimension::range(0.0, 1.2),
//! ];
//! let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(42);
//! let coder = KanervaCoder::builder(&dims, 2000, Activation::Nearest { k: 10 }).uniform(&mut rng)?;
//! let mut buf = EncodeBuffer::new();
//! let active = coder.encode(&[10.0, 350.0, 180.0, 12.5, 0.3], &mut buf)?;
//! assert_eq!(active.len(), 10);
//! assert!(active.iter().all(|&i| (i as usize) < coder.num_prototypes()));
//! // 350° is -10°: the same state, the same features.
//! let again = active.to_vec();
//! assert_eq!(coder.encode(&[10.0, -10.0, 180.0, 12.5, 0.3], &mut buf)?, &again[..]);
//! // Bad input is an error.
//! assert_eq!(coder.encode(&[f64::NAN, 0.0, 0.0, 0.0, 0.0], &mut buf), Err(KanervaError::NonFinite { index: 0 }));
//! assert!(coder.encode(&[1.0, 2.0], &mut buf).is_err());
//! # Ok::<(), KanervaError>(())
//! ```
//!
//! # Example: a radius, and its fall-back
//!
//! ```
//! use kanerva::{Activation, Dimension, EncodeBuffer, KanervaCoder};
//! let dims = [Dimension::range(0.0, 10.0)];
//! // Three prototypes at 1, 2 and 8; a radius of 0.15 (1.5 in the variable's units).
//! let coder = KanervaCoder::builder(&dims, 3, Activation::Radius { radius: 0.15 }).at_states(&[1.0, 2.0, 8.0])?;
//! let mut buf = EncodeBuffer::new();
//! assert_eq!(coder.encode(&[1.5], &mut buf)?, &[0, 1]);
//! assert_eq!(coder.encode(&[5.5], &mut buf)?, &[2]);    // none within 1.5: the nearest, 8
//! # Ok::<(), kanerva::KanervaError>(())
//! ```
//!
//! # Determinism
//!
//! The crate owns no randomness: [`Builder::uniform`] and [`KanervaCoder::adapt`] draw from the generator
//! passed in, in a documented order, so the same seed (of a portable generator such as `rand_pcg`) gives the
//! same prototypes, bit for bit. Distances are plain `f32` arithmetic in the unit cube, dimension 0 first.
//!
//! # References
//!
//! * P. Kanerva, *Sparse Distributed Memory*, MIT Press, 1988.
//! * K. Kostiadis and H. Hu, "KaBaGe-RL: Kanerva-based generalisation and reinforcement learning for
//!   possession football", IROS 2001.
//! * B. Ratitch and D. Precup, "Sparse distributed memories for on-line value-based reinforcement learning",
//!   ECML 2004.
//! * C. Wu and W. Meleis, "Adaptive Kanerva-based function approximation for multi-agent systems", AAMAS
//!   2008 (visit frequencies, prototype deletion and splitting).
//! * R. S. Sutton and A. G. Barto, *Reinforcement Learning: An Introduction*, 2nd ed., 2018, §9.5.5
//!   (Kanerva coding).

mod adapt;
mod coder;
mod dimension;
mod error;
mod names;
mod search;

pub use adapt::{AdaptConfig, AdaptReport, ReleaseConfig};
pub use coder::{
    Activation, Builder, EncodeBuffer, KanervaCoder, Search, DEFAULT_STATE_MEMORY, MAX_PROTOTYPES,
};
pub use dimension::Dimension;
pub use error::KanervaError;
pub use search::Norm;
