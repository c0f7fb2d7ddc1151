//! Text forms of the closest-point search and the transition window, as
//! `cnmp blend --search` and `--window` (and the Python package) name them.

use std::str::FromStr;

use crate::closest::Search;
use crate::error::{Error, Result};
use crate::settings::Window;

impl FromStr for Search {
    type Err = Error;

    /// `all-pairs` or `same-time`.
    ///
    /// ```
    /// assert_eq!("same-time".parse::<blend::Search>().unwrap(), blend::Search::SameTime);
    /// ```
    fn from_str(s: &str) -> Result<Self> {
        match s.trim() {
            "all-pairs" => Ok(Search::AllPairs),
            "same-time" => Ok(Search::SameTime),
            _ => Err(Error::InvalidSetting {
                name: "search",
                reason: format!("unknown search `{s}` (expected all-pairs or same-time)"),
            }),
        }
    }
}

impl FromStr for Window {
    type Err = Error;

    /// `span` or `closest[:W]` with W in [0, 1] (default 0.2).
    ///
    /// ```
    /// use blend::Window;
    /// assert_eq!("closest:0.5".parse::<Window>().unwrap(), Window::Closest { width: 0.5 });
    /// assert!("closest:3".parse::<Window>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Self> {
        let bad = || Error::InvalidSetting {
            name: "window",
            reason: format!("`{s}` is not span or closest[:W] with W in [0, 1]"),
        };
        match s.trim().split_once(':') {
            None if s.trim() == "span" => Ok(Window::Span),
            None if s.trim() == "closest" => Ok(Window::Closest { width: 0.2 }),
            Some(("closest", w)) => {
                let width: f64 = w.trim().parse().map_err(|_| bad())?;
                if (0.0..=1.0).contains(&width) {
                    Ok(Window::Closest { width })
                } else {
                    Err(bad())
                }
            }
            _ => Err(bad()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn searches_and_windows_parse() {
        assert_eq!("all-pairs".parse::<Search>().unwrap(), Search::AllPairs);
        assert!("some".parse::<Search>().is_err());
        assert_eq!("span".parse::<Window>().unwrap(), Window::Span);
        assert_eq!(
            "closest".parse::<Window>().unwrap(),
            Window::Closest { width: 0.2 }
        );
        for bad in ["closest:x", "closest:-0.1", "wide", ""] {
            assert!(bad.parse::<Window>().is_err(), "{bad}");
        }
    }
}
