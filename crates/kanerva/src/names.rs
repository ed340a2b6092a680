//! The names [`Norm`] and [`Search`] have in text formats (configuration files, command lines, other
//! languages' bindings): [`Norm::name`], [`Search::name`], their `FromStr` inverses and `Display`.

use std::fmt;
use std::str::FromStr;

use crate::coder::Search;
use crate::error::KanervaError;
use crate::search::Norm;

impl Norm {
    /// Every norm, in declaration order.
    pub const ALL: [Norm; 3] = [Norm::LInf, Norm::L1, Norm::L2];

    /// The norm's name: `"linf"`, `"l1"` or `"l2"`, as serde writes it and [`str::parse`] reads it.
    ///
    /// ```
    /// use kanerva::Norm;
    /// assert_eq!(Norm::L2.name(), "l2");
    /// assert_eq!("linf".parse::<Norm>(), Ok(Norm::LInf));
    /// assert!("l3".parse::<Norm>().unwrap_err().to_string().contains(r#""linf", "l1" or "l2""#));
    /// ```
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Norm::LInf => "linf",
            Norm::L1 => "l1",
            Norm::L2 => "l2",
        }
    }
}

impl Search {
    /// Every search, in declaration order.
    pub const ALL: [Search; 5] = [
        Search::Auto,
        Search::Plain,
        Search::Scan,
        Search::Window,
        Search::Tree,
    ];

    /// The search's name: `"auto"`, `"plain"`, `"scan"`, `"window"` or `"tree"`, as serde writes it and
    /// [`str::parse`] reads it.
    ///
    /// ```
    /// use kanerva::Search;
    /// assert_eq!(Search::Tree.name(), "tree");
    /// assert_eq!("window".parse::<Search>(), Ok(Search::Window));
    /// ```
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Search::Auto => "auto",
            Search::Plain => "plain",
            Search::Scan => "scan",
            Search::Window => "window",
            Search::Tree => "tree",
        }
    }
}

/// The variant of `all` named `name`, or [`KanervaError::UnknownName`] listing every name.
fn parse_named<T: Copy>(
    kind: &'static str,
    name: &str,
    all: &[T],
    name_of: fn(T) -> &'static str,
) -> Result<T, KanervaError> {
    if let Some(&v) = all.iter().find(|&&v| name_of(v) == name) {
        return Ok(v);
    }
    let quoted: Vec<String> = all.iter().map(|&v| format!("{:?}", name_of(v))).collect();
    let choices = match quoted.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    };
    Err(KanervaError::UnknownName {
        kind,
        name: name.to_owned(),
        choices,
    })
}

impl FromStr for Norm {
    type Err = KanervaError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        parse_named("norm", s, &Norm::ALL, Norm::name)
    }
}

impl FromStr for Search {
    type Err = KanervaError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        parse_named("search", s, &Search::ALL, Search::name)
    }
}

impl fmt::Display for Norm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for Search {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each of `all` parses back from its name, displays as it, and serde writes that name.
    fn check_names<T>(all: &[T], name_of: fn(T) -> &'static str)
    where
        T: Copy
            + fmt::Debug
            + PartialEq
            + fmt::Display
            + FromStr<Err = KanervaError>
            + serde::Serialize,
    {
        for &v in all {
            assert_eq!(name_of(v).parse::<T>(), Ok(v));
            assert_eq!(v.to_string(), name_of(v));
            assert_eq!(
                serde_json::to_string(&v).unwrap(),
                format!("{:?}", name_of(v))
            );
        }
    }

    #[test]
    fn every_name_parses_back_and_is_the_serde_name() {
        check_names(&Norm::ALL, Norm::name);
        check_names(&Search::ALL, Search::name);
    }

    #[test]
    fn an_unknown_name_is_an_error_listing_the_choices() {
        let e = "L2".parse::<Norm>().unwrap_err();
        assert_eq!(
            e.to_string(),
            r#"unknown norm "L2": expected "linf", "l1" or "l2""#
        );
        let e = "fast".parse::<Search>().unwrap_err();
        assert_eq!(
            e.to_string(),
            r#"unknown search "fast": expected "auto", "plain", "scan", "window" or "tree""#
        );
    }
}
