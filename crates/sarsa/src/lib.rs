//! Generic SMDP linear Sarsa(λ) over sparse binary features. Work in progress: see issue 4.
