//! Names of unit enums written once: [`named_enum!`](crate::named_enum).

/// Gives a unit-only enum its names: `NAMES` (declaration order), `name()`, `from_name()` and
/// `Display`, and with a kind also `FromStr`, whose error is `unknown(kind, name, &NAMES)` of
/// [`ConfigError`](crate::ConfigError) or of the error type given after `=>` (any type with an
/// `unknown(&'static str, impl Into<String>, &[&str])` constructor).
///
/// The names should be the enum's serde names, so the string form and the JSON form agree.
///
/// ```
/// use quadsmc_env::{named_enum, ConfigError};
///
/// #[derive(Clone, Copy, Debug, PartialEq)]
/// enum Gait {
///     Walk,
///     Trot,
/// }
/// named_enum!(Gait: "gait" { Walk => "walk", Trot => "trot" });
///
/// assert_eq!(Gait::NAMES, ["walk", "trot"]);
/// assert_eq!("trot".parse::<Gait>(), Ok(Gait::Trot));
/// assert_eq!(Gait::Walk.to_string(), "walk");
/// let e: ConfigError = "run".parse::<Gait>().unwrap_err();
/// assert_eq!(e.to_string(), "unknown gait `run` (expected one of: walk, trot)");
/// ```
#[macro_export]
macro_rules! named_enum {
    ($ty:ident { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every accepted name, in declaration order.
            pub const NAMES: [&'static str; [$($name),+].len()] = [$($name),+];

            /// This value's name (its serde form).
            pub fn name(&self) -> &'static str {
                match self {
                    $(Self::$variant => $name,)+
                }
            }

            /// The value called exactly `name`, if there is one.
            pub fn from_name(name: &str) -> ::core::option::Option<Self> {
                match name {
                    $($name => ::core::option::Option::Some(Self::$variant),)+
                    _ => ::core::option::Option::None,
                }
            }
        }

        impl ::core::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
    ($ty:ident: $kind:literal { $($variant:ident => $name:literal),+ $(,)? }) => {
        $crate::named_enum!($ty: $kind => $crate::ConfigError { $($variant => $name),+ });
    };
    ($ty:ident: $kind:literal => $err:ty { $($variant:ident => $name:literal),+ $(,)? }) => {
        $crate::named_enum!($ty { $($variant => $name),+ });

        impl ::core::str::FromStr for $ty {
            type Err = $err;
            fn from_str(s: &str) -> ::core::result::Result<Self, $err> {
                Self::from_name(s).ok_or_else(|| <$err>::unknown($kind, s, &Self::NAMES))
            }
        }
    };
}
