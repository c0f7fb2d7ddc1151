//! Settings checked once: an operation's settings type implements
//! [`Settings`], [`Settings::check`] turns it into [`Checked`] settings,
//! and the operation takes either ([`AsChecked`]): checked ones as they
//! are, unchecked ones checked first (linfa's `ParamGuard`). A refused
//! setting is an error naming it ([`SettingError`]), which a front end
//! words with its own flag or keyword.

use std::borrow::Cow;
use std::ops::Deref;

/// An operation's settings (training, prediction, a blend, a plan, a
/// benchmark), checked by one function before any work uses them.
pub trait Settings: Clone {
    /// The error of a refused setting (naming it: [`SettingError`]).
    type Error;

    /// Checks every setting; the error names the first one refused.
    fn validate(&self) -> Result<(), Self::Error>;

    /// These settings, checked: the form the work takes.
    fn check(self) -> Result<Checked<Self>, Self::Error> {
        self.validate()?;
        Ok(Checked(self))
    }
}

/// Settings that passed their [`Settings::validate`]; read-only, so they
/// stay valid. Only [`Settings::check`] makes one.
///
/// ```
/// use cnmp_core::{PassThroughSetting, Precision, PredictConfig, Settings};
///
/// let config = PredictConfig { pass_through: "0.3".parse()?, precision: Precision::F32 };
/// let checked = config.check()?;
/// assert_eq!(checked.pass_through, PassThroughSetting::Length(0.3));
/// let bad = PredictConfig { pass_through: PassThroughSetting::Length(-1.0), ..PredictConfig::default() };
/// let e = bad.check().unwrap_err();
/// assert_eq!(cnmp_core::SettingError::setting(&e).map(|s| s.0), Some("pass_through"));
/// # Ok::<(), cnmp_core::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Checked<T>(T);

impl<T> Checked<T> {
    /// The settings themselves (to change and check again).
    pub fn into_inner(self) -> T {
        self.0
    }
}

impl<T> Deref for Checked<T> {
    type Target = T;

    fn deref(&self) -> &T {
        &self.0
    }
}

/// What an operation takes as its settings: [`Checked`] ones as they are,
/// or unchecked ones, which it checks first. Either way the work sees
/// checked settings, checked once.
pub trait AsChecked<T: Settings> {
    /// The checked settings.
    fn as_checked(&self) -> Result<Cow<'_, Checked<T>>, T::Error>;
}

impl<T: Settings> AsChecked<T> for T {
    fn as_checked(&self) -> Result<Cow<'_, Checked<T>>, T::Error> {
        Ok(Cow::Owned(self.clone().check()?))
    }
}

impl<T: Settings> AsChecked<T> for Checked<T> {
    fn as_checked(&self) -> Result<Cow<'_, Checked<T>>, T::Error> {
        Ok(Cow::Borrowed(self))
    }
}

/// An error that may be a refused setting: the setting's name (the name of
/// its field or keyword, snake case, such as `start_obs`) and why it is
/// refused, so that a front end can say it with its own flag or keyword
/// (`--start-obs: ...`, `start_obs: ...`) in one place.
pub trait SettingError {
    /// `(name, reason)` when this error refuses a setting.
    fn setting(&self) -> Option<(&'static str, &str)>;
}
