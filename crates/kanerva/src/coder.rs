//! [`KanervaCoder`]: prototypes in the unit cube, and a state's active prototypes.

use std::fmt;

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::dimension::Dimension;
use crate::error::KanervaError;
use crate::search::blocks::Blocks;
use crate::search::tree::Tree;
use crate::search::window::Window;
use crate::search::{
    distance, scan_plain, wrap_of, Collector, KLInf, Kernel, Nearest, Norm, Query, Within, KL1, KL2,
};

/// The largest number of prototypes a coder accepts (2^24: 16,777,216).
pub const MAX_PROTOTYPES: usize = 1 << 24;

/// Which prototypes a state activates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Activation {
    /// Every prototype within `radius` of the state (distance `<= radius`, in unit-cube units: `0.1` is a tenth of
    /// every dimension's range). A state with no prototype that close activates the **single nearest** one
    /// instead (ties to the lower index), so no state ever activates zero features.
    Radius {
        /// Finite and positive, in unit-cube units.
        radius: f64,
    },
    /// The `k` nearest prototypes (ties to the lower index): always exactly `k` features (all the placed
    /// prototypes if fewer are placed, see [`Builder::unplaced`]).
    Nearest {
        /// Between 1 and the number of prototypes.
        k: u32,
    },
    /// The `k` nearest of the prototypes within `radius` (ties to the lower index): between 1 and `k` features.
    /// A state with no prototype within `radius` activates the **single nearest** one, as with
    /// [`Activation::Radius`]. The radius bounds the search from its start, so this costs about what a radius
    /// query costs, and the cap bounds the features where prototypes are dense.
    NearestWithin {
        /// Between 1 and the number of prototypes.
        k: u32,
        /// Finite and positive, in unit-cube units.
        radius: f64,
    },
}

/// How [`KanervaCoder::encode`] finds the active prototypes. Every choice gives the same answer as
/// [`KanervaCoder::encode_plain`], bit for bit; they differ only in speed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Search {
    /// Chosen from the number of dimensions and prototypes and the activation
    /// ([`KanervaCoder::auto_search`]).
    #[default]
    Auto,
    /// Every prototype, in index order, one at a time (the reference).
    Plain,
    /// Every prototype, 16 at a time in struct-of-arrays blocks (one SIMD pass computes 16 distances).
    Scan,
    /// Prototypes sorted by their widest coordinate: only the blocks whose coordinate can be in reach are
    /// scanned.
    Window,
    /// A k-d tree whose leaves are blocks, pruned by bounding boxes.
    Tree,
}

/// Reusable buffers for [`KanervaCoder::encode`]: the active indices and the search's scratch space. Keep one
/// per thread and pass it to every call; after the first few calls encoding allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct EncodeBuffer {
    indices: Vec<u32>,
    unit: Vec<f32>,
    inner: Vec<f32>,
    best: Vec<(f32, u32)>,
    stack: Vec<(f32, u32)>,
}

impl EncodeBuffer {
    /// Empty buffers.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The active prototypes of the last successful encoding, in ascending order.
    #[must_use]
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }
}

/// The derived search structure (rebuilt whenever the prototypes change; never saved).
#[derive(Clone, Debug)]
enum Index {
    Plain,
    /// No prototype placed.
    Empty,
    Scan(Blocks),
    Window(Window),
    Tree(Tree),
}

/// Maps a state (one `f64` per [`Dimension`]) to the indices of its active prototypes (Kanerva coding).
///
/// The coder holds a fixed number of prototypes, points of the unit cube (each dimension scaled by its range, or
/// wrapped by its period). A state activates the prototypes within a radius of it, or its `k` nearest
/// ([`Activation`]); each active prototype is one binary feature, so a linear learner's value is the sum of the
/// active prototypes' weights. Memory is the number of prototypes, whatever the number of dimensions.
///
/// Build one with [`KanervaCoder::builder`]. Prototypes are placed uniformly at random from a generator the
/// caller passes ([`Builder::uniform`]), or at given states ([`Builder::at_states`]); [`visit`](Self::visit)
/// counts how often each is active and remembers recent states, and [`adapt`](Self::adapt) moves rarely
/// visited prototypes to where the visits are.
///
/// ```
/// use kanerva::{Activation, Dimension, KanervaCoder, EncodeBuffer};
/// use rand::SeedableRng;
///
/// let dims = [Dimension::range(-1.2, 0.6), Dimension::periodic(0.0, 360.0)];
/// let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
/// let coder = KanervaCoder::builder(&dims, 500, Activation::Nearest { k: 6 }).uniform(&mut rng)?;
/// let mut buf = EncodeBuffer::new();
/// let active = coder.encode(&[-0.5, 350.0], &mut buf)?.to_vec();
/// assert_eq!(active.len(), 6);
/// assert!(active.windows(2).all(|w| w[0] < w[1]));       // ascending, distinct
/// assert_eq!(coder.encode(&[-0.5, -10.0], &mut buf)?, &active[..]); // the same angle
/// # Ok::<(), kanerva::KanervaError>(())
/// ```
#[derive(Clone, Serialize, Deserialize)]
#[serde(try_from = "SavedCoder", into = "SavedCoder")]
pub struct KanervaCoder {
    dims: Vec<Dimension>,
    periodic: Vec<bool>,
    /// Per dimension, 1 if periodic, else ∞ (see `search::diff`).
    wrap: Vec<f32>,
    /// The searches' dimension order: `perm[j]` is the caller's dimension at internal position `j`, periodic
    /// dimensions first.
    perm: Vec<usize>,
    n_periodic: usize,
    /// `wrap` in internal order.
    wrap_inner: Vec<f32>,
    /// The prototypes' coordinates in internal order (row-major), which every search reads.
    inner: Vec<f32>,
    activation: Activation,
    norm: Norm,
    search: Search,
    /// Row-major unit coordinates, `dims.len()` per prototype (zeros for a free slot).
    protos: Vec<f32>,
    /// Whether each slot holds a prototype; a free slot is never active ([`Builder::unplaced`]).
    placed: Vec<bool>,
    /// The free slots, highest first (so that `pop` gives the lowest).
    free: Vec<u32>,
    /// Prototypes placed since the index was built, which every fast search scans besides the index.
    pending: Blocks,
    pending_count: usize,
    visits: Vec<u64>,
    /// Recently visited states in unit coordinates, a ring of `memory_capacity` states.
    memory: Vec<f32>,
    memory_capacity: u32,
    memory_next: u32,
    /// The bound a radius query compares distances with (the radius, squared for L2).
    radius_bound: f32,
    index: Index,
}

/// Sets up a [`KanervaCoder`]: start from [`KanervaCoder::builder`], choose options, finish with
/// [`uniform`](Self::uniform) or [`at_states`](Self::at_states).
#[derive(Clone, Debug)]
pub struct Builder {
    dims: Vec<Dimension>,
    prototypes: usize,
    activation: Activation,
    norm: Norm,
    search: Search,
    memory_capacity: u32,
}

/// Recent states remembered for [`KanervaCoder::adapt`] by default.
pub const DEFAULT_STATE_MEMORY: u32 = 1024;

impl Builder {
    /// The distance ([`Norm::LInf`] by default).
    #[must_use]
    pub fn norm(mut self, norm: Norm) -> Self {
        self.norm = norm;
        self
    }

    /// The search method ([`Search::Auto`] by default); it changes only the speed, never the answer.
    #[must_use]
    pub fn search(mut self, search: Search) -> Self {
        self.search = search;
        self
    }

    /// How many recently visited states [`KanervaCoder::visit`] remembers for [`KanervaCoder::adapt`]
    /// ([`DEFAULT_STATE_MEMORY`] by default; 0 to remember none).
    #[must_use]
    pub fn state_memory(mut self, states: u32) -> Self {
        self.memory_capacity = states;
        self
    }

    /// Places the prototypes uniformly at random in the unit cube: prototype `i`'s coordinates are the `i`-th
    /// group of `dims` draws of `rng.random::<f32>()` (in `[0, 1)`), so the same generator state gives the same
    /// coder.
    ///
    /// # Errors
    /// Any invalid setting: see [`KanervaError`].
    pub fn uniform<R: Rng + ?Sized>(self, rng: &mut R) -> Result<KanervaCoder, KanervaError> {
        self.check()?;
        let protos = (0..self.prototypes * self.dims.len())
            .map(|_| rng.random::<f32>())
            .collect();
        let placed = vec![true; self.prototypes];
        KanervaCoder::assemble(self, protos, placed)
    }

    /// Leaves every slot free: no prototype is placed yet, and [`KanervaCoder::place`] or
    /// [`KanervaCoder::visit_placing`] put prototypes at states as they come (lowest free slot first), up to the
    /// number of prototypes. Until then a state activates only placed prototypes (none at all while none is).
    ///
    /// # Errors
    /// Any invalid setting: see [`KanervaError`].
    pub fn unplaced(self) -> Result<KanervaCoder, KanervaError> {
        self.check()?;
        let n = self.prototypes;
        let protos = vec![0.0; n * self.dims.len()];
        KanervaCoder::assemble(self, protos, vec![false; n])
    }

    /// Places prototype `i` at the state `states[i · dims .. (i + 1) · dims]` (row-major, in the variables'
    /// own units, scaled and clamped or wrapped like a state); the number of prototypes set in
    /// [`KanervaCoder::builder`] must be `states.len() / dims`.
    ///
    /// # Errors
    /// [`KanervaError::DimensionMismatch`] if `states` does not hold exactly that many states,
    /// [`KanervaError::NonFinite`] for a NaN or infinite value (its index in `states`), or any invalid setting.
    pub fn at_states(self, states: &[f64]) -> Result<KanervaCoder, KanervaError> {
        self.check()?;
        let d = self.dims.len();
        if states.len() != self.prototypes * d {
            return Err(KanervaError::DimensionMismatch {
                expected: self.prototypes * d,
                found: states.len(),
            });
        }
        if let Some(index) = states.iter().position(|x| !x.is_finite()) {
            return Err(KanervaError::NonFinite { index });
        }
        let protos = states
            .iter()
            .enumerate()
            .map(|(i, &x)| self.dims[i % d].unit(x))
            .collect();
        let placed = vec![true; self.prototypes];
        KanervaCoder::assemble(self, protos, placed)
    }

    fn check(&self) -> Result<(), KanervaError> {
        if self.dims.is_empty() {
            return Err(KanervaError::NoDimensions);
        }
        for (i, d) in self.dims.iter().enumerate() {
            d.validate(i)?;
        }
        if self.prototypes == 0 || self.prototypes > MAX_PROTOTYPES {
            return Err(KanervaError::PrototypeCount {
                requested: self.prototypes,
                max: MAX_PROTOTYPES,
            });
        }
        check_activation(self.activation, self.norm, self.prototypes)?;
        Ok(())
    }
}

/// The bound a distance is compared with for `radius` (squared for L2), or the error.
fn radius_bound(radius: f64, norm: Norm) -> Result<f32, KanervaError> {
    let r = radius as f32;
    let bound = if norm == Norm::L2 { r * r } else { r };
    if !radius.is_finite() || radius <= 0.0 || bound <= 0.0 || !bound.is_finite() {
        return Err(KanervaError::BadRadius { radius });
    }
    Ok(bound)
}

fn check_k(k: u32, prototypes: usize) -> Result<(), KanervaError> {
    if k == 0 || k as usize > prototypes {
        return Err(KanervaError::BadK {
            k: k as usize,
            prototypes,
        });
    }
    Ok(())
}

fn check_activation(a: Activation, norm: Norm, prototypes: usize) -> Result<f32, KanervaError> {
    match a {
        Activation::Nearest { k } => {
            check_k(k, prototypes)?;
            Ok(0.0)
        }
        Activation::Radius { radius } => radius_bound(radius, norm),
        Activation::NearestWithin { k, radius } => {
            check_k(k, prototypes)?;
            radius_bound(radius, norm)
        }
    }
}

impl KanervaCoder {
    /// Starts a coder of `prototypes` prototypes over `dims`, activating by `activation`.
    #[must_use]
    pub fn builder(dims: &[Dimension], prototypes: usize, activation: Activation) -> Builder {
        Builder {
            dims: dims.to_vec(),
            prototypes,
            activation,
            norm: Norm::default(),
            search: Search::default(),
            memory_capacity: DEFAULT_STATE_MEMORY,
        }
    }

    fn assemble(b: Builder, protos: Vec<f32>, placed: Vec<bool>) -> Result<Self, KanervaError> {
        let radius_bound = check_activation(b.activation, b.norm, b.prototypes)?;
        let d = b.dims.len();
        let mut coder = Self {
            periodic: b.dims.iter().map(Dimension::is_periodic).collect(),
            wrap: b.dims.iter().map(|d| wrap_of(d.is_periodic())).collect(),
            perm: Vec::new(),
            n_periodic: 0,
            wrap_inner: Vec::new(),
            inner: Vec::new(),
            dims: b.dims,
            activation: b.activation,
            norm: b.norm,
            search: b.search,
            placed,
            free: Vec::new(),
            pending: Blocks::new(d),
            pending_count: 0,
            visits: vec![0; b.prototypes],
            memory: Vec::new(),
            memory_capacity: b.memory_capacity,
            memory_next: 0,
            protos,
            radius_bound,
            index: Index::Plain,
        };
        coder.refresh_free();
        coder.rebuild_index();
        Ok(coder)
    }

    /// The search [`Search::Auto`] uses for `dims` dimensions, `prototypes` prototypes and `activation`, from
    /// the measurements in the crate's README:
    ///
    /// * fewer than 64 prototypes: [`Search::Scan`];
    /// * k nearest: [`Search::Tree`], except [`Search::Scan`] above 8 dimensions with fewer than 1,000
    ///   prototypes;
    /// * a radius, or the k nearest within one: [`Search::Window`], except [`Search::Tree`] up to 8 dimensions
    ///   from 10,000 prototypes.
    #[must_use]
    pub fn auto_search(dims: usize, prototypes: usize, activation: Activation) -> Search {
        let few_dims = dims <= 8;
        match activation {
            _ if prototypes < 64 => Search::Scan,
            Activation::Nearest { .. } if few_dims || prototypes >= 1000 => Search::Tree,
            Activation::Nearest { .. } => Search::Scan,
            Activation::Radius { .. } | Activation::NearestWithin { .. }
                if few_dims && prototypes >= 10_000 =>
            {
                Search::Tree
            }
            Activation::Radius { .. } | Activation::NearestWithin { .. } => Search::Window,
        }
    }

    /// The search actually used (never [`Search::Auto`]).
    #[must_use]
    pub fn effective_search(&self) -> Search {
        match self.search {
            Search::Auto => {
                Self::auto_search(self.dims.len(), self.num_prototypes(), self.activation)
            }
            s => s,
        }
    }

    pub(crate) fn rebuild_index(&mut self) {
        let d = self.dims.len();
        self.perm = (0..d).filter(|&j| self.periodic[j]).collect();
        self.n_periodic = self.perm.len();
        self.perm.extend((0..d).filter(|&j| !self.periodic[j]));
        self.wrap_inner = self.perm.iter().map(|&j| self.wrap[j]).collect();
        let periodic_inner: Vec<bool> = self.perm.iter().map(|&j| self.periodic[j]).collect();
        self.inner.clear();
        for p in self.protos.chunks_exact(d) {
            self.inner.extend(self.perm.iter().map(|&j| p[j]));
        }
        self.pending.clear();
        self.pending_count = 0;
        let ids: Vec<u32> = (0..self.num_prototypes() as u32)
            .filter(|&i| self.placed[i as usize])
            .collect();
        self.index = match self.effective_search() {
            Search::Plain | Search::Auto => Index::Plain,
            _ if ids.is_empty() => Index::Empty,
            Search::Scan => {
                let mut blocks = Blocks::new(d);
                blocks.push_group(&self.inner, &ids);
                Index::Scan(blocks)
            }
            Search::Window => Index::Window(Window::build(&self.inner, d, &periodic_inner, &ids)),
            Search::Tree => Index::Tree(Tree::build(&self.inner, d, &ids)),
        };
    }

    /// Prototypes placed since the last index build beyond which [`place`](Self::place) rebuilds it: a fast
    /// search scans them all, so they stay few against what the index spares.
    fn pending_limit(&self) -> usize {
        256.max(self.num_placed() / 64)
    }

    /// Changes the search method (and rebuilds its index); the answers stay the same.
    pub fn set_search(&mut self, search: Search) {
        self.search = search;
        self.rebuild_index();
    }

    // ---- Accessors ---------------------------------------------------------------------------------------

    /// The dimensions.
    #[must_use]
    pub fn dimensions(&self) -> &[Dimension] {
        &self.dims
    }

    /// The number of prototypes (fixed for the coder's life): feature indices are below it.
    #[must_use]
    pub fn num_prototypes(&self) -> usize {
        self.visits.len()
    }

    /// How many slots hold a prototype (all of them unless the coder was built [`unplaced`](Builder::unplaced)
    /// or [`release`](Self::release) freed some).
    #[must_use]
    pub fn num_placed(&self) -> usize {
        self.num_prototypes() - self.free.len()
    }

    /// Whether slot `i` holds a prototype (false beyond the last slot).
    #[must_use]
    pub fn is_placed(&self, i: usize) -> bool {
        self.placed.get(i).copied().unwrap_or(false)
    }

    /// The activation rule.
    #[must_use]
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// The distance.
    #[must_use]
    pub fn norm(&self) -> Norm {
        self.norm
    }

    /// The configured search method (possibly [`Search::Auto`]; see [`effective_search`](Self::effective_search)).
    #[must_use]
    pub fn search(&self) -> Search {
        self.search
    }

    /// Prototype `i`'s unit coordinates (`None` for a free slot or beyond the last one).
    #[must_use]
    pub fn prototype_unit(&self, i: usize) -> Option<&[f32]> {
        if !self.is_placed(i) {
            return None;
        }
        let d = self.dims.len();
        self.protos.get(i * d..(i + 1) * d)
    }

    /// Prototype `i` in the variables' own units (`None` for a free slot or beyond the last one).
    #[must_use]
    pub fn prototype(&self, i: usize) -> Option<Vec<f64>> {
        self.prototype_unit(i).map(|u| {
            u.iter()
                .zip(&self.dims)
                .map(|(&u, d)| d.value_of_unit(u))
                .collect()
        })
    }

    /// How often each prototype was active in [`visit`](Self::visit) or [`record_visits`](Self::record_visits)
    /// since the coder was built, [`reset_visits`](Self::reset_visits) or [`adapt`](Self::adapt).
    #[must_use]
    pub fn visit_counts(&self) -> &[u64] {
        &self.visits
    }

    /// The number of states [`visit`](Self::visit) currently remembers (at most the builder's
    /// [`state_memory`](Builder::state_memory)).
    #[must_use]
    pub fn remembered_states(&self) -> usize {
        self.memory.len() / self.dims.len()
    }

    // ---- Encoding ----------------------------------------------------------------------------------------

    /// Scales `state` into `buf.unit`, checking it.
    fn to_unit(&self, state: &[f64], unit: &mut Vec<f32>) -> Result<(), KanervaError> {
        if state.len() != self.dims.len() {
            return Err(KanervaError::DimensionMismatch {
                expected: self.dims.len(),
                found: state.len(),
            });
        }
        unit.clear();
        for (index, (&x, d)) in state.iter().zip(&self.dims).enumerate() {
            if !x.is_finite() {
                return Err(KanervaError::NonFinite { index });
            }
            unit.push(d.unit(x));
        }
        Ok(())
    }

    /// The active prototypes of `state`, in ascending order, written into `buf` (and borrowed from it).
    ///
    /// * [`Activation::Radius`]: every prototype within the radius; if there is none, the single nearest.
    /// * [`Activation::Nearest`]: the `k` nearest, ties broken toward the lower index.
    ///
    /// # Errors
    /// [`KanervaError::DimensionMismatch`] if `state` does not have one value per dimension,
    /// [`KanervaError::NonFinite`] for a NaN or infinite value. `buf` then holds no indices.
    pub fn encode<'b>(
        &self,
        state: &[f64],
        buf: &'b mut EncodeBuffer,
    ) -> Result<&'b [u32], KanervaError> {
        self.encode_with(state, buf, false)
    }

    /// The same answer as [`encode`](Self::encode), always by the plain scan (every prototype in index order):
    /// the reference the fast searches are tested against.
    ///
    /// # Errors
    /// As [`encode`](Self::encode).
    pub fn encode_plain<'b>(
        &self,
        state: &[f64],
        buf: &'b mut EncodeBuffer,
    ) -> Result<&'b [u32], KanervaError> {
        self.encode_with(state, buf, true)
    }

    fn encode_with<'b>(
        &self,
        state: &[f64],
        buf: &'b mut EncodeBuffer,
        plain: bool,
    ) -> Result<&'b [u32], KanervaError> {
        let mut unit = std::mem::take(&mut buf.unit);
        let result = self.to_unit(state, &mut unit);
        if result.is_ok() {
            self.active_of_unit(&unit, buf, plain);
        } else {
            buf.indices.clear();
        }
        buf.unit = unit;
        result.map(|()| &buf.indices[..])
    }

    /// The active prototypes of the unit-coordinate state `unit` into `buf.indices`; the nearest active
    /// prototype's distance (in the norm's units: squared for L2), `None` when none is placed.
    fn active_of_unit(&self, unit: &[f32], buf: &mut EncodeBuffer, plain: bool) -> Option<f32> {
        match self.norm {
            Norm::LInf => self.active_k::<KLInf>(unit, buf, plain),
            Norm::L1 => self.active_k::<KL1>(unit, buf, plain),
            Norm::L2 => self.active_k::<KL2>(unit, buf, plain),
        }
    }

    fn active_k<K: Kernel>(
        &self,
        unit: &[f32],
        buf: &mut EncodeBuffer,
        plain: bool,
    ) -> Option<f32> {
        buf.inner.clear();
        buf.inner.extend(self.perm.iter().map(|&j| unit[j]));
        let inner = std::mem::take(&mut buf.inner);
        let nearest = self.active_inner::<K>(&inner, buf, plain);
        buf.inner = inner;
        nearest
    }

    fn active_inner<K: Kernel>(
        &self,
        inner: &[f32],
        buf: &mut EncodeBuffer,
        plain: bool,
    ) -> Option<f32> {
        let query = Query {
            q: inner,
            wrap: &self.wrap_inner,
            periodic: self.n_periodic,
        };
        // The previous answer in `buf` (a warm start): any `k` placed prototypes bound the `k`-th nearest.
        let warm = match self.activation {
            Activation::Nearest { k } | Activation::NearestWithin { k, .. } if !plain => {
                self.warm_bound::<K>(query, &buf.indices, k as usize)
            }
            _ => None,
        };
        buf.indices.clear();
        let (k, cap) = match self.activation {
            Activation::Radius { .. } => {
                let mut c = Within::new(self.radius_bound, &mut buf.indices);
                self.offer_all::<K, _>(query, &mut c, &mut buf.stack, plain);
                let nearest = c.nearest;
                if !buf.indices.is_empty() {
                    buf.indices.sort_unstable();
                    return Some(nearest);
                }
                (1, f32::INFINITY)
            }
            Activation::Nearest { k } => (k as usize, f32::INFINITY),
            Activation::NearestWithin { k, .. } => (k as usize, self.radius_bound),
        };
        // Starting from the warm bound finds the same prototypes: at least `k` lie within it, so every one of
        // the `k` nearest does (a prototype at exactly the bound is still offered and settled by index).
        let start = match warm {
            Some(w) if w < cap => w,
            _ => cap,
        };
        let mut c = Nearest::within(k, start, &mut buf.best);
        self.offer_all::<K, _>(query, &mut c, &mut buf.stack, plain);
        let mut nearest = c.finish();
        if nearest.is_none() && cap.is_finite() {
            // None within the radius: the single nearest.
            let mut c = Nearest::new(1, &mut buf.best);
            self.offer_all::<K, _>(query, &mut c, &mut buf.stack, plain);
            nearest = c.finish();
        }
        buf.indices.extend(buf.best.iter().map(|&(_, i)| i));
        buf.indices.sort_unstable();
        nearest
    }

    /// The distance of the farthest of the first `k` placed prototypes among `previous` (the last answer of the
    /// caller's buffer, usually a nearby state's), an upper bound of the `k`-th nearest distance; `None` when
    /// `previous` holds fewer than `k` placed prototypes of this coder. The distances are computed as every
    /// search computes them, so the bound compares exactly.
    fn warm_bound<K: Kernel>(&self, query: Query<'_>, previous: &[u32], k: usize) -> Option<f32> {
        if previous.len() < k {
            return None;
        }
        let d = self.dims.len();
        let (mut far, mut n) = (0.0f32, 0);
        for &i in previous {
            let i = i as usize;
            if self.placed.get(i) == Some(&true) {
                let dist = distance::<K>(&self.inner[i * d..(i + 1) * d], query);
                if dist > far {
                    far = dist;
                }
                n += 1;
                if n == k {
                    return Some(far);
                }
            }
        }
        None
    }

    /// Offers every placed prototype the collector's bound does not rule out: by the plain scan, or by the index
    /// and the pending prototypes.
    fn offer_all<K: Kernel, C: Collector>(
        &self,
        query: Query<'_>,
        c: &mut C,
        stack: &mut Vec<(f32, u32)>,
        plain: bool,
    ) {
        let d = self.dims.len();
        if plain {
            scan_plain::<K, _>(&self.inner, &self.placed, d, query, c);
            return;
        }
        match &self.index {
            Index::Plain => {
                scan_plain::<K, _>(&self.inner, &self.placed, d, query, c);
                return;
            }
            Index::Empty => {}
            Index::Scan(b) => b.scan::<K, _>(0..b.num_blocks(), query, c),
            Index::Window(w) => {
                let bound = c.bound();
                if bound.is_finite() {
                    let radius = if self.norm == Norm::L2 {
                        bound.sqrt()
                    } else {
                        bound
                    };
                    w.within::<K, _>(query, radius, c);
                } else {
                    w.nearest::<K, _>(query, c);
                }
            }
            Index::Tree(t) => t.search::<K, _>(query, c, stack),
        }
        self.pending
            .scan::<K, _>(0..self.pending.num_blocks(), query, c);
    }

    /// For each unit-coordinate state of `states` (in the searches' dimension order), the distance (in the
    /// norm's units: squared for L2) to its nearest placed prototype among those `keep` accepts, ∞ if none;
    /// through a k-d tree over those prototypes.
    pub(crate) fn nearest_distances(
        &self,
        states: &[Vec<f32>],
        keep: impl Fn(usize) -> bool,
    ) -> Vec<f32> {
        let ids: Vec<u32> = (0..self.num_prototypes() as u32)
            .filter(|&i| self.placed[i as usize] && keep(i as usize))
            .collect();
        if ids.is_empty() {
            return vec![f32::INFINITY; states.len()];
        }
        let d = self.dims.len();
        let tree = Tree::build(&self.inner, d, &ids);
        let (mut best, mut stack) = (Vec::new(), Vec::new());
        states
            .iter()
            .map(|q| {
                let query = Query {
                    q,
                    wrap: &self.wrap_inner,
                    periodic: self.n_periodic,
                };
                let mut c = Nearest::new(1, &mut best);
                match self.norm {
                    Norm::LInf => tree.search::<KLInf, _>(query, &mut c, &mut stack),
                    Norm::L1 => tree.search::<KL1, _>(query, &mut c, &mut stack),
                    Norm::L2 => tree.search::<KL2, _>(query, &mut c, &mut stack),
                }
                c.finish().unwrap_or(f32::INFINITY)
            })
            .collect()
    }

    /// A unit-coordinate point in the searches' dimension order.
    pub(crate) fn to_inner(&self, unit: &[f32]) -> Vec<f32> {
        self.perm.iter().map(|&j| unit[j]).collect()
    }

    /// The distance (in the norm's units: squared for L2) between two points in the searches' dimension order.
    pub(crate) fn inner_distance(&self, a: &[f32], b: &[f32]) -> f32 {
        let query = Query {
            q: b,
            wrap: &self.wrap_inner,
            periodic: self.n_periodic,
        };
        match self.norm {
            Norm::LInf => crate::search::distance::<KLInf>(a, query),
            Norm::L1 => crate::search::distance::<KL1>(a, query),
            Norm::L2 => crate::search::distance::<KL2>(a, query),
        }
    }

    // ---- Visits --------------------------------------------------------------------------------------------

    /// Encodes `state` as [`encode`](Self::encode) does, then counts one visit of each active prototype and
    /// remembers the state (the most recent [`state_memory`](Builder::state_memory) states are kept) for
    /// [`adapt`](Self::adapt).
    ///
    /// # Errors
    /// As [`encode`](Self::encode); a failed call counts and remembers nothing.
    pub fn visit<'b>(
        &mut self,
        state: &[f64],
        buf: &'b mut EncodeBuffer,
    ) -> Result<&'b [u32], KanervaError> {
        self.encode(state, buf)?;
        self.count_visit(buf);
        Ok(&buf.indices)
    }

    /// Counts the visit of `buf`'s active prototypes and remembers its state.
    fn count_visit(&mut self, buf: &EncodeBuffer) {
        for &i in &buf.indices {
            self.visits[i as usize] = self.visits[i as usize].saturating_add(1);
        }
        if self.memory_capacity > 0 {
            let d = self.dims.len();
            if self.remembered_states() < self.memory_capacity as usize {
                self.memory.extend_from_slice(&buf.unit);
            } else {
                let at = self.memory_next as usize * d;
                self.memory[at..at + d].copy_from_slice(&buf.unit);
            }
            self.memory_next = (self.memory_next + 1) % self.memory_capacity;
        }
    }

    /// As [`visit`](Self::visit), placing a prototype first where the state is poorly covered: if no prototype
    /// lies within `min_distance` of `state` (in unit-cube units, in the coder's norm; none is placed, or the
    /// nearest is farther) and a slot is free, the lowest free slot takes the state's unit coordinates, so that
    /// it is active (at distance 0). Allocation on demand, as a growing tile table adds the tiles it meets,
    /// within a memory fixed in advance (Ratitch & Precup's dynamic allocation).
    ///
    /// ```
    /// use kanerva::{Activation, Dimension, EncodeBuffer, KanervaCoder};
    /// let dims = [Dimension::range(0.0, 10.0)];
    /// let mut coder = KanervaCoder::builder(&dims, 3, Activation::NearestWithin { k: 2, radius: 0.25 }).unplaced()?;
    /// let mut buf = EncodeBuffer::new();
    /// assert_eq!(coder.encode(&[5.0], &mut buf)?, &[] as &[u32]);      // nothing placed yet
    /// assert_eq!(coder.visit_placing(&[5.0], &mut buf, 0.1)?, &[0]);   // slot 0 placed at 5
    /// assert_eq!(coder.visit_placing(&[5.5], &mut buf, 0.1)?, &[0]);   // 0.05 from it: covered
    /// assert_eq!(coder.visit_placing(&[7.0], &mut buf, 0.1)?, &[0, 1]); // 0.2 away: slot 1 at 7, both within 0.25
    /// assert_eq!(coder.num_placed(), 2);
    /// # Ok::<(), kanerva::KanervaError>(())
    /// ```
    ///
    /// # Errors
    /// As [`encode`](Self::encode), and [`KanervaError::BadRadius`] for a `min_distance` that is negative or not
    /// finite; a failed call changes nothing.
    pub fn visit_placing<'b>(
        &mut self,
        state: &[f64],
        buf: &'b mut EncodeBuffer,
        min_distance: f64,
    ) -> Result<&'b [u32], KanervaError> {
        let limit = self
            .placing_bound(min_distance)
            .inspect_err(|_| buf.indices.clear())?;
        let mut unit = std::mem::take(&mut buf.unit);
        if let Err(e) = self.to_unit(state, &mut unit) {
            buf.indices.clear();
            buf.unit = unit;
            return Err(e);
        }
        let nearest = self.active_of_unit(&unit, buf, false);
        if !self.free.is_empty() && nearest.is_none_or(|d| d > limit) {
            self.place_unit(&unit);
            self.active_of_unit(&unit, buf, false);
        }
        buf.unit = unit;
        self.count_visit(buf);
        Ok(&buf.indices)
    }

    /// The bound a distance is compared with for `min_distance` (squared for L2).
    fn placing_bound(&self, min_distance: f64) -> Result<f32, KanervaError> {
        if !(min_distance.is_finite() && min_distance >= 0.0) {
            return Err(KanervaError::BadRadius {
                radius: min_distance,
            });
        }
        let r = min_distance as f32;
        Ok(if self.norm == Norm::L2 { r * r } else { r })
    }

    /// Puts a prototype at `state` (scaled and clamped or wrapped like a state) in the lowest free slot, and
    /// returns the slot; `None` when every slot holds a prototype (nothing changes then).
    ///
    /// # Errors
    /// As [`encode`](Self::encode); nothing changes then.
    pub fn place(&mut self, state: &[f64]) -> Result<Option<u32>, KanervaError> {
        let mut unit = Vec::with_capacity(self.dims.len());
        self.to_unit(state, &mut unit)?;
        Ok(self.place_unit(&unit))
    }

    /// Puts a prototype at the unit-coordinate point `unit` in the lowest free slot.
    fn place_unit(&mut self, unit: &[f32]) -> Option<u32> {
        let i = self.free.pop()?;
        let d = self.dims.len();
        let at = i as usize * d;
        self.protos[at..at + d].copy_from_slice(unit);
        for (j, &p) in self.perm.iter().enumerate() {
            self.inner[at + j] = unit[p];
        }
        self.placed[i as usize] = true;
        if matches!(self.index, Index::Plain) {
            return Some(i);
        }
        if self.pending_count >= self.pending_limit() || matches!(self.index, Index::Empty) {
            self.rebuild_index();
        } else {
            self.pending.push_one(&self.inner, i);
            self.pending_count += 1;
        }
        Some(i)
    }

    /// Counts one visit of each prototype in `active` (for a caller that encodes with [`encode`](Self::encode)
    /// and counts later). Remembers no state.
    ///
    /// # Errors
    /// [`KanervaError::BadIndex`] if an index is not below [`num_prototypes`](Self::num_prototypes) or names a
    /// free slot; nothing is counted then.
    pub fn record_visits(&mut self, active: &[u32]) -> Result<(), KanervaError> {
        if let Some(&index) = active.iter().find(|&&i| !self.is_placed(i as usize)) {
            return Err(KanervaError::BadIndex {
                index,
                prototypes: self.num_prototypes(),
            });
        }
        for &i in active {
            self.visits[i as usize] = self.visits[i as usize].saturating_add(1);
        }
        Ok(())
    }

    /// Sets every visit count to zero and forgets the remembered states.
    pub fn reset_visits(&mut self) {
        self.visits.iter_mut().for_each(|v| *v = 0);
        self.memory.clear();
        self.memory_next = 0;
    }

    /// Rebuilds the free list from `placed`.
    pub(crate) fn refresh_free(&mut self) {
        self.free = (0..self.num_prototypes() as u32)
            .rev()
            .filter(|&i| !self.placed[i as usize])
            .collect();
    }

    pub(crate) fn parts_mut(&mut self) -> AdaptParts<'_> {
        AdaptParts {
            periodic: &self.periodic,
            placed: &mut self.placed,
            protos: &mut self.protos,
            visits: &mut self.visits,
            memory: &self.memory,
            memory_next: self.memory_next as usize,
        }
    }
}

/// The pieces of a coder [`adapt`](crate::KanervaCoder::adapt) changes.
pub(crate) struct AdaptParts<'a> {
    pub(crate) periodic: &'a [bool],
    pub(crate) placed: &'a mut [bool],
    pub(crate) protos: &'a mut [f32],
    pub(crate) visits: &'a mut [u64],
    pub(crate) memory: &'a [f32],
    pub(crate) memory_next: usize,
}

impl fmt::Debug for KanervaCoder {
    /// A summary: the dimensions and settings, not the prototypes.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("KanervaCoder")
            .field("dimensions", &self.dims)
            .field("prototypes", &self.num_prototypes())
            .field("placed", &self.num_placed())
            .field("activation", &self.activation)
            .field("norm", &self.norm)
            .field("search", &self.effective_search())
            .field("visits", &self.visits.iter().sum::<u64>())
            .field("remembered_states", &self.remembered_states())
            .finish_non_exhaustive()
    }
}

impl PartialEq for KanervaCoder {
    /// Equal configuration, prototypes, visit counts and remembered states (the index is derived from those).
    fn eq(&self, other: &Self) -> bool {
        self.dims == other.dims
            && self.activation == other.activation
            && self.norm == other.norm
            && self.search == other.search
            && self.protos == other.protos
            && self.placed == other.placed
            && self.visits == other.visits
            && self.memory == other.memory
            && self.memory_capacity == other.memory_capacity
            && self.memory_next == other.memory_next
    }
}

// ---- Saving ------------------------------------------------------------------------------------------------

/// The saved form: the configuration, the prototypes' unit coordinates and which slots hold one, the visit
/// counts and the remembered states, in fixed-width types; loading checks all of it and rebuilds the search
/// index.
#[derive(Serialize, Deserialize)]
struct SavedCoder {
    dims: Vec<Dimension>,
    activation: Activation,
    norm: Norm,
    search: Search,
    prototypes: Vec<f32>,
    placed: Vec<bool>,
    visits: Vec<u64>,
    memory_capacity: u32,
    memory_next: u32,
    memory: Vec<f32>,
}

impl From<KanervaCoder> for SavedCoder {
    fn from(c: KanervaCoder) -> Self {
        Self {
            dims: c.dims,
            activation: c.activation,
            norm: c.norm,
            search: c.search,
            prototypes: c.protos,
            placed: c.placed,
            visits: c.visits,
            memory_capacity: c.memory_capacity,
            memory_next: c.memory_next,
            memory: c.memory,
        }
    }
}

impl TryFrom<SavedCoder> for KanervaCoder {
    type Error = KanervaError;

    fn try_from(s: SavedCoder) -> Result<Self, KanervaError> {
        let n = s.visits.len();
        let builder = KanervaCoder::builder(&s.dims, n, s.activation)
            .norm(s.norm)
            .search(s.search)
            .state_memory(s.memory_capacity);
        builder.check()?;
        let d = s.dims.len();
        if s.prototypes.len() != n * d || s.placed.len() != n {
            return Err(KanervaError::Corrupt(
                "prototype coordinates or slots do not match the visit counts",
            ));
        }
        let in_cube = |coords: &[f32]| {
            coords.chunks_exact(d).all(|p| {
                p.iter()
                    .zip(&s.dims)
                    .all(|(&u, dim)| (0.0..=1.0).contains(&u) && !(dim.is_periodic() && u >= 1.0))
            })
        };
        if !in_cube(&s.prototypes) {
            return Err(KanervaError::Corrupt(
                "a prototype coordinate is outside the unit cube",
            ));
        }
        let remembered = s.memory.len() / d;
        if !s.memory.len().is_multiple_of(d)
            || remembered > s.memory_capacity as usize
            || (remembered < s.memory_capacity as usize && s.memory_next as usize != remembered)
            || (s.memory_capacity > 0 && s.memory_next >= s.memory_capacity)
            || (s.memory_capacity == 0 && s.memory_next != 0)
        {
            return Err(KanervaError::Corrupt("inconsistent remembered states"));
        }
        if !in_cube(&s.memory) {
            return Err(KanervaError::Corrupt(
                "a remembered state is outside the unit cube",
            ));
        }
        if s.placed
            .iter()
            .zip(&s.visits)
            .any(|(&placed, &v)| !placed && v > 0)
        {
            return Err(KanervaError::Corrupt("a free slot has visits"));
        }
        let mut coder = KanervaCoder::assemble(builder, s.prototypes, s.placed)?;
        coder.visits = s.visits;
        coder.memory = s.memory;
        coder.memory_next = s.memory_next;
        Ok(coder)
    }
}
