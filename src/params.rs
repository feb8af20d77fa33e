//! Checked hyper-parameter builders, as linfa's `ParamGuard`: a builder with
//! one setter per value, `check()` returning the validated type whose values
//! are private and read through getters, and deserialisation that checks too
//! (a model file with a bad value is refused where it is read).
//!
//! [`checked_params!`](crate::checked_params) writes the two types around a
//! module's private values struct; the module writes the values' `Default` (its
//! defaults, once) and their `validate` (the rules, naming the bad value).
//! [`crate::hmm::HdpVarHmmParams`] and [`crate::introspect::MonitorParams`]
//! follow the same contract with presets of their own.

/// Declare `$values` (private), the builder `$builder` and the validated
/// `$valid` over it. The values type must implement `Default` and
/// `fn validate(&self) -> Result<(), $err>`; `$err: Display` (serde reports it).
#[macro_export]
macro_rules! checked_params {
    (
        $(#[$bmeta:meta])*
        pub struct $builder:ident;
        $(#[$vmeta:meta])*
        pub struct $valid:ident;
        values $values:ident, error $err:ty;
        $( $field:ident : $ty:ty = $doc:literal ),+ $(,)?
    ) => {
        /// The values of both the builder and the validated parameters.
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        struct $values {
            $( #[doc = $doc] $field: $ty, )+
        }

        $(#[$bmeta])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(transparent)]
        pub struct $builder($values);

        $(#[$vmeta])*
        #[derive(Debug, Clone, PartialEq)]
        pub struct $valid($values);

        impl Default for $builder {
            fn default() -> Self {
                Self(<$values>::default())
            }
        }

        impl Default for $valid {
            /// The defaults, valid by construction (each module tests that
            /// its defaults pass `check`).
            fn default() -> Self {
                Self(<$values>::default())
            }
        }

        impl $builder {
            $(
                #[doc = concat!("Set: ", $doc)]
                pub fn $field(mut self, v: $ty) -> Self {
                    self.0.$field = v;
                    self
                }
            )+

            /// Check every value: the validated parameters, or the first
            /// problem, naming the value.
            pub fn check(&self) -> Result<$valid, $err> {
                self.0.validate()?;
                Ok($valid(self.0.clone()))
            }
        }

        impl $valid {
            $(
                #[doc = $doc]
                pub fn $field(&self) -> $ty {
                    self.0.$field.clone()
                }
            )+
        }

        impl From<$valid> for $builder {
            /// Back to a builder, to change a value and check again.
            fn from(p: $valid) -> Self {
                Self(p.0)
            }
        }

        impl TryFrom<$builder> for $valid {
            type Error = $err;
            fn try_from(p: $builder) -> Result<Self, $err> {
                p.check()
            }
        }

        impl serde::Serialize for $valid {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                self.0.serialize(s)
            }
        }

        impl<'de> serde::Deserialize<'de> for $valid {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let b = <$builder as serde::Deserialize>::deserialize(d)?;
                b.check().map_err(serde::de::Error::custom)
            }
        }
    };
}
