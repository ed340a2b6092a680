//! The soccer dribbling task on top of `soccer-sim`. Work in progress: see issue 5.
