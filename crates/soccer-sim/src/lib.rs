//! 2D soccer physics matching rcssserver 14.0.3.
