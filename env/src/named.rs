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

/// The serde field names of a struct `T` (as `#[derive(Deserialize)]` declares them, in
/// declaration order), for the checks that keyword lists, stubs and docs name exactly its
/// fields.
///
/// ```
/// use quadsmc_env::named::field_names;
/// #[derive(serde::Deserialize)]
/// struct Rates {
///     physics_hz: f64,
///     control_hz: f64,
/// }
/// assert_eq!(field_names::<Rates>(), ["physics_hz", "control_hz"]);
/// ```
pub fn field_names<T: serde::de::DeserializeOwned>() -> &'static [&'static str] {
    use serde::de::{Error, Visitor};

    #[derive(Debug)]
    struct Fields(&'static [&'static str]);
    impl std::fmt::Display for Fields {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("field names")
        }
    }
    impl std::error::Error for Fields {}
    impl Error for Fields {
        fn custom<M: std::fmt::Display>(_: M) -> Self {
            Fields(&[])
        }
    }
    struct Probe;
    impl<'de> serde::Deserializer<'de> for Probe {
        type Error = Fields;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Fields> {
            Err(Fields(&[]))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _visitor: V,
        ) -> Result<V::Value, Fields> {
            Err(Fields(fields))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
            ignored_any
        }
    }
    match T::deserialize(Probe) {
        Err(Fields(f)) => f,
        Ok(_) => &[],
    }
}
