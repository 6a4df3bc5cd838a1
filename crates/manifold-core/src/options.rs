//! The shape every option struct of riepbd shares, as linfa's
//! `params().check()`: `#[non_exhaustive]` fields with their defaults,
//! `new()`, one builder-style setter per field with the field's name, and a
//! `check()` that returns the options or an
//! [`InputError::InvalidParameter`](crate::InputError::InvalidParameter) naming the
//! field and its value. [`option_setters!`](crate::option_setters) writes the
//! first two; `check()` is each struct's own.

/// Writes `new()` (the [`Default`] options) and one setter per listed field,
/// named as the field and taking its type, for an option struct:
///
/// ```
/// #[derive(Debug, Clone, Default)]
/// #[non_exhaustive]
/// pub struct Stop {
///     /// Largest step still counted as a move.
///     pub tol: f64,
///     /// Iteration cap.
///     pub max_iter: usize,
/// }
/// riepbd_manifold_core::option_setters!(Stop { tol: f64, max_iter: usize });
///
/// let stop = Stop::new().tol(1e-9).max_iter(50);
/// assert_eq!((stop.tol, stop.max_iter), (1e-9, 50));
/// ```
///
/// Options with a required argument write their own constructor and take
/// only the setters, `option_setters!(setters Fit { em: EmOptions })`.
#[macro_export]
macro_rules! option_setters {
    ($options:ident { $($field:ident: $ty:ty),* $(,)? }) => {
        impl $options {
            /// The default options (the same as [`Default::default`]).
            #[must_use]
            pub fn new() -> Self {
                <Self as ::core::default::Default>::default()
            }
        }
        $crate::option_setters!(setters $options { $($field: $ty),* });
    };
    (setters $options:ident { $($field:ident: $ty:ty),* $(,)? }) => {
        impl $options {
            $(
                #[doc = concat!("Sets [`", stringify!($field), "`](Self::", stringify!($field), ").")]
                #[must_use]
                pub fn $field(mut self, $field: $ty) -> Self {
                    self.$field = $field;
                    self
                }
            )*
        }
    };
}
