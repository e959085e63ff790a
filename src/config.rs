//! The configuration file, checked once: every table is parsed into its stage's settings
//! and each value checked, and a bad one is refused with a [`ConfigError`] that names its
//! key and its value.

/// Why a configuration was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// Not TOML, an unknown key, or a value of the wrong type (TOML's own message names the
    /// key and where it stands).
    #[error("{0}")]
    Parse(String),
    /// A value out of its range.
    #[error("{key} = {value}: {reason}")]
    Invalid { key: String, value: String, reason: String },
    /// A gesture threshold out of its range (the gesture crate's message names the key).
    #[error("gestures.{0}")]
    Gestures(String),
}

impl ConfigError {
    pub fn invalid(key: impl Into<String>, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        ConfigError::Invalid { key: key.into(), value: value.to_string(), reason: reason.into() }
    }
}

impl ConfigError {
    /// TOML's error as one line: where it stands in `text` and what is wrong (TOML's own
    /// message names the key).
    pub fn parse(text: &str, e: &toml::de::Error) -> Self {
        let message = e.message().lines().next().unwrap_or("").trim().to_string();
        match e.span() {
            Some(s) => {
                let line = 1 + text[..s.start.min(text.len())].matches('\n').count();
                ConfigError::Parse(format!("line {line}: {message}"))
            }
            None => ConfigError::Parse(message),
        }
    }
}

/// Check that each of `values` (key, value) is a finite number of at least 0.
pub fn non_negative(values: &[(&str, f32)]) -> Result<(), ConfigError> {
    match values.iter().find(|(_, x)| !(x.is_finite() && *x >= 0.0)) {
        Some((key, x)) => Err(ConfigError::invalid(*key, x, "must be a non-negative number")),
        None => Ok(()),
    }
}

/// Check that each of `values` (key, value) is a finite number above 0.
pub fn positive(values: &[(&str, f32)]) -> Result<(), ConfigError> {
    match values.iter().find(|(_, x)| !(x.is_finite() && *x > 0.0)) {
        Some((key, x)) => Err(ConfigError::invalid(*key, x, "must be a positive number")),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_value_is_named_with_its_key() {
        let e = non_negative(&[("a.b", 1.0), ("a.c", -2.0)]).expect_err("negative");
        assert_eq!(e.to_string(), "a.c = -2: must be a non-negative number");
        assert!(positive(&[("a.d", f32::NAN)]).expect_err("nan").to_string().starts_with("a.d = NaN"));
        assert!(positive(&[("a.e", 0.5)]).is_ok());
    }

    #[test]
    fn a_parse_error_is_one_line_with_its_line_number() {
        let text = "[a]\nx = 1\ny = =\n";
        let e = toml::from_str::<toml::Table>(text).expect_err("bad");
        let msg = ConfigError::parse(text, &e).to_string();
        assert!(msg.starts_with("line 3: "), "{msg}");
        assert_eq!(msg.lines().count(), 1, "{msg}");
    }
}
