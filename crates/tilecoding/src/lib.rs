//! Tile coding (CMAC) that refuses hash collisions. Work in progress: see issue 3.
