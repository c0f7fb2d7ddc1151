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

/// `e`'s message in a front end's words: a refused setting as `NAME:
/// REASON`, `NAME` being what `name_of` gives for the setting's name (a
/// flag, a keyword); the message as it is where `name_of` gives none or
/// `e` refuses no setting.
///
/// ```
/// let e = cnmp_core::Error::InvalidConfig { name: "start_obs", reason: "must be finite".into() };
/// let flag = |name: &str| Some(format!("--{}", name.replace('_', "-")));
/// assert_eq!(cnmp_core::worded_with(&e, flag), "--start-obs: must be finite");
/// ```
pub fn worded_with<E, N>(e: &E, name_of: impl FnOnce(&'static str) -> Option<N>) -> String
where
    E: SettingError + std::fmt::Display + ?Sized,
    N: std::fmt::Display,
{
    match e.setting() {
        Some((name, reason)) => match name_of(name) {
            Some(n) => format!("{n}: {reason}"),
            None => e.to_string(),
        },
        None => e.to_string(),
    }
}

/// Implements [`SettingError`] for a crate's error enum: its variant that
/// refuses a setting (`{ name: &'static str, reason: String }`, named
/// first) gives `(name, reason)`, each variant named after it that wraps a
/// lower crate's error (`Variant(inner)`) passes on the inner error's
/// refused setting, and every other variant is none.
///
/// ```
/// #[derive(Debug)]
/// enum Error {
///     InvalidSetting { name: &'static str, reason: String },
///     Core(cnmp_core::Error),
///     Io(std::io::Error),
/// }
/// cnmp_core::impl_setting_error!(Error { InvalidSetting, Core });
///
/// use cnmp_core::SettingError;
/// let e = Error::InvalidSetting { name: "steps", reason: "must be positive".into() };
/// assert_eq!(e.setting(), Some(("steps", "must be positive")));
/// assert_eq!(Error::Io(std::io::ErrorKind::Other.into()).setting(), None);
/// ```
#[macro_export]
macro_rules! impl_setting_error {
    ($error:ty { $refused:ident $(, $wraps:ident)* $(,)? }) => {
        impl $crate::SettingError for $error {
            fn setting(&self) -> ::std::option::Option<(&'static str, &str)> {
                #[allow(unreachable_patterns)]
                match self {
                    Self::$refused { name, reason } => Some((name, reason)),
                    $(Self::$wraps(e) => $crate::SettingError::setting(e),)*
                    _ => None,
                }
            }
        }
    };
}
