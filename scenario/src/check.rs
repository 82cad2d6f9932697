//! Range checks after parsing: every failure is a [`ConfigError`] naming the file,
//! the dotted field (with an index for lists) and the reason.

use hilo_model::error::ConfigError;

/// Where the values being checked came from.
#[derive(Clone, Copy)]
pub struct Check<'a> {
    pub file: &'a str,
}

pub type Checked = Result<(), ConfigError>;

impl Check<'_> {
    pub fn err(&self, field: &str, reason: impl Into<String>) -> ConfigError {
        ConfigError::new(self.file, field, reason)
    }
    pub fn finite(&self, field: &str, x: f64) -> Checked {
        if x.is_finite() {
            Ok(())
        } else {
            Err(self.err(field, "must be a finite number"))
        }
    }
    pub fn positive(&self, field: &str, x: f64) -> Checked {
        self.finite(field, x)?;
        if x > 0.0 {
            Ok(())
        } else {
            Err(self.err(field, format!("must be > 0, got {x}")))
        }
    }
    pub fn non_negative(&self, field: &str, x: f64) -> Checked {
        self.finite(field, x)?;
        if x >= 0.0 {
            Ok(())
        } else {
            Err(self.err(field, format!("must be ≥ 0, got {x}")))
        }
    }
    /// Finite numbers; a list's field is named with its index.
    pub fn all_finite(&self, field: &str, xs: &[f64]) -> Checked {
        for (i, x) in xs.iter().enumerate() {
            self.finite(&format!("{field}[{i}]"), *x)?;
        }
        Ok(())
    }
    /// Gains: finite and > 0 each, named with the index (entry 0 when the file gave
    /// one number for all).
    pub fn gains(&self, field: &str, xs: &[f64]) -> Checked {
        self.all_finite(field, xs)?;
        match xs.iter().position(|g| *g <= 0.0) {
            Some(i) => Err(self.err(
                &format!("{field}[{i}]"),
                format!("gain must be > 0, got {}", xs[i]),
            )),
            None => Ok(()),
        }
    }
    /// Gains that may be 0 (Γ = 0: adaptation off): finite and ≥ 0 each, named with
    /// the index.
    pub fn gains_non_negative(&self, field: &str, xs: &[f64]) -> Checked {
        self.all_finite(field, xs)?;
        match xs.iter().position(|g| *g < 0.0) {
            Some(i) => Err(self.err(
                &format!("{field}[{i}]"),
                format!("gain must be ≥ 0, got {}", xs[i]),
            )),
            None => Ok(()),
        }
    }
    /// Finite numbers ≥ 0 each (e.g. a damping), named with the index.
    pub fn all_non_negative(&self, field: &str, xs: &[f64]) -> Checked {
        for (i, x) in xs.iter().enumerate() {
            self.non_negative(&format!("{field}[{i}]"), *x)?;
        }
        Ok(())
    }
    /// Finite numbers > 0 each (e.g. a torque limit), named with the index.
    pub fn all_positive(&self, field: &str, xs: &[f64]) -> Checked {
        for (i, x) in xs.iter().enumerate() {
            self.positive(&format!("{field}[{i}]"), *x)?;
        }
        Ok(())
    }
}
