//! What a comparison allows, in the terms the trusted suites use: a per-channel absolute
//! difference (VK-GL-CTS's thresholds, piglit's LSB), a number or fraction of pixels over it
//! (Skia Gold, Blender's `--failpercent`), an ignored border (Gold, Filament), an edge mask (CTS
//! position deviation, Gold's Sobel mode) and FLIP mean or percentile (wgpu).

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

/// The largest difference a channel may have.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Channel {
    /// In 8-bit steps: `n / 255` on the [0, 1] scale (`--tolerance 1lsb`).
    Lsb(f64),
    /// On the stored scale (`--tolerance 0.004`): for an EXR, in its own (linear, unclamped) units.
    Absolute(f64),
}

impl Channel {
    /// The limit on the [0, 1] scale.
    pub fn limit(self) -> f64 {
        match self {
            Channel::Lsb(n) => n / 255.0,
            Channel::Absolute(a) => a,
        }
    }
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Channel::Lsb(n) => write!(f, "{n}lsb"),
            Channel::Absolute(a) => write!(f, "{a}"),
        }
    }
}

impl FromStr for Channel {
    type Err = String;

    /// `1lsb` (any case, `lsb` optional after a space) or a plain number such as `0.004`; finite
    /// and not negative.
    fn from_str(text: &str) -> Result<Channel, String> {
        let t = text.trim().to_ascii_lowercase();
        let (number, lsb) = match t.strip_suffix("lsb") {
            Some(n) => (n.trim(), true),
            None => (t.as_str(), false),
        };
        let value = number
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| {
                format!("\"{text}\" is not a tolerance: give 8-bit steps (1lsb) or a number (0.004), at least 0")
            })?;
        Ok(if lsb {
            Channel::Lsb(value)
        } else {
            Channel::Absolute(value)
        })
    }
}

/// How many compared pixels may be over the channel tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MaxFailing {
    /// A fraction of the compared pixels, 0 to 1 (`--max-failing 0.1%` or `0.001`).
    Fraction(f64),
    /// A number of pixels (`--max-failing 12px`).
    Pixels(u64),
}

impl MaxFailing {
    /// Whether `failing` of `compared` pixels is within the limit.
    pub fn allows(self, failing: u64, compared: u64) -> bool {
        match self {
            MaxFailing::Fraction(f) => failing as f64 <= f * compared as f64,
            MaxFailing::Pixels(n) => failing <= n,
        }
    }
}

impl fmt::Display for MaxFailing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MaxFailing::Fraction(x) => write!(f, "{}%", x * 100.0),
            MaxFailing::Pixels(n) => write!(f, "{n}px"),
        }
    }
}

impl FromStr for MaxFailing {
    type Err = String;

    /// `0.1%`, a fraction `0.001`, or a count `12px`.
    fn from_str(text: &str) -> Result<MaxFailing, String> {
        let t = text.trim().to_ascii_lowercase();
        let bad = || {
            format!("\"{text}\" is not a pixel limit: give a percentage (0.1%), a fraction (0.001) or a count (12px)")
        };
        if let Some(n) = t.strip_suffix("px") {
            return n
                .trim()
                .parse::<u64>()
                .map(MaxFailing::Pixels)
                .map_err(|_| bad());
        }
        let (number, per) = match t.strip_suffix('%') {
            Some(n) => (n.trim(), 100.0),
            None => (t.as_str(), 1.0),
        };
        number
            .parse::<f64>()
            .ok()
            .map(|v| v / per)
            .filter(|v| (0.0..=1.0).contains(v))
            .map(MaxFailing::Fraction)
            .ok_or_else(bad)
    }
}

/// A FLIP percentile and the largest value it may have: `--flip-percentile 99:0.1` is p99 <= 0.1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlipPercentile {
    /// The percentile, in (0, 100].
    pub percentile: f64,
    /// Its largest allowed FLIP value, in [0, 1].
    pub max: f64,
}

impl FromStr for FlipPercentile {
    type Err = String;

    fn from_str(text: &str) -> Result<FlipPercentile, String> {
        let bad = || {
            format!("\"{text}\" is not PERCENTILE:MAX with the percentile in (0, 100] and MAX in [0, 1] (e.g. 99:0.1)")
        };
        let (p, max) = text.split_once(':').ok_or_else(bad)?;
        let percentile = p.trim().parse::<f64>().map_err(|_| bad())?;
        let max = max.trim().parse::<f64>().map_err(|_| bad())?;
        let in_range = percentile > 0.0 && percentile <= 100.0 && (0.0..=1.0).contains(&max);
        if !in_range {
            return Err(bad());
        }
        Ok(FlipPercentile { percentile, max })
    }
}

/// Everything a comparison allows. [`Tolerance::default`] is exact: 0 LSB, no pixel over it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tolerance {
    /// The largest difference of any channel (RGBA) of a compared pixel.
    pub channel: Channel,
    /// How many compared pixels may exceed `channel`.
    pub max_failing: MaxFailing,
    /// Pixels this wide at each side of the image are not compared.
    pub border: u32,
    /// Pixels at a step of the expected image are not compared: a pixel whose 3x3 neighbourhood in
    /// the expected image has a channel that differs from its own by more than this (on the
    /// [0, 1] scale). A one-pixel shift of an edge changes only such pixels.
    pub edge_step: Option<f64>,
    /// The largest mean FLIP error allowed.
    pub flip_mean: Option<f64>,
    /// A FLIP percentile and its largest allowed value.
    pub flip_percentile: Option<FlipPercentile>,
}

impl Default for Tolerance {
    fn default() -> Tolerance {
        Tolerance {
            channel: Channel::Lsb(0.0),
            max_failing: MaxFailing::Pixels(0),
            border: 0,
            edge_step: None,
            flip_mean: None,
            flip_percentile: None,
        }
    }
}

impl Tolerance {
    /// The lighting contract's bar, what `illum check` and the tests hold a render to against the
    /// f64 reference (away from its geometric edge mask): every channel within 1 LSB, no pixel
    /// over it.
    pub fn contract() -> Tolerance {
        Tolerance {
            channel: Channel::Lsb(1.0),
            ..Tolerance::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerances_parse_as_the_suites_write_them() {
        assert_eq!("1lsb".parse(), Ok(Channel::Lsb(1.0)));
        assert_eq!("2 LSB".parse(), Ok(Channel::Lsb(2.0)));
        assert_eq!("0.004".parse(), Ok(Channel::Absolute(0.004)));
        assert!("-1lsb".parse::<Channel>().is_err());
        assert!("NaN".parse::<Channel>().is_err());
        assert_eq!("0.1%".parse(), Ok(MaxFailing::Fraction(0.001)));
        assert_eq!("0.25".parse(), Ok(MaxFailing::Fraction(0.25)));
        assert_eq!("12px".parse(), Ok(MaxFailing::Pixels(12)));
        assert!("150%".parse::<MaxFailing>().is_err());
        assert_eq!(
            "99:0.1".parse(),
            Ok(FlipPercentile {
                percentile: 99.0,
                max: 0.1
            })
        );
        assert!("0:0.1".parse::<FlipPercentile>().is_err());
        assert!("99".parse::<FlipPercentile>().is_err());
    }

    #[test]
    fn pixel_limits_count_fractions_of_the_compared_pixels() {
        assert!(MaxFailing::Fraction(0.001).allows(1, 1000));
        assert!(!MaxFailing::Fraction(0.001).allows(2, 1000));
        assert!(MaxFailing::Pixels(3).allows(3, 10));
        assert!(!MaxFailing::Pixels(3).allows(4, 10));
    }
}
