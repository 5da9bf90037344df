//! Checked conversion of `uint32_t` fields to the header's C enums.
//!
//! Each `#[repr(u32)] pub enum mt_…` stays written out, because cbindgen reads the source
//! without expanding macros; [`checked_c_enum!`] next to it lists the variants once and
//! implements [`CEnum`]. A value outside the enum is an error listing every valid value by its
//! C name — derived from the Rust names with cbindgen's rule (`[enum] prefix_with_name`,
//! `rename_variants = "ScreamingSnakeCase"` in `cbindgen.toml`), never typed by hand.

use crate::status::{Failure, FfiResult};

/// A C enum whose values arrive as `uint32_t`; implemented by [`checked_c_enum!`].
pub(crate) trait CEnum: Copy + 'static {
    /// The Rust name of the enum, the first part of each C name (`mt_integration`).
    const NAME: &'static str;
    /// Every variant, in the order the error message lists them.
    const VARIANTS: &'static [Self];

    /// The Rust name of the variant (`LeastSquares`).
    fn variant_name(self) -> &'static str;

    /// The value in the header.
    fn raw(self) -> u32;

    /// The name in the header (`MT_INTEGRATION_POISSON`).
    fn c_name(self) -> String {
        screaming_snake(&format!("{}_{}", Self::NAME, self.variant_name()))
    }

    /// The variant whose value is `raw`; any other value is an error naming `field`.
    fn from_raw(raw: u32, field: &str) -> FfiResult<Self> {
        Self::from_raw_among(raw, field, Self::VARIANTS)
    }

    /// As [`CEnum::from_raw`], where only the variants in `allowed` are valid.
    fn from_raw_among(raw: u32, field: &str, allowed: &[Self]) -> FfiResult<Self> {
        allowed
            .iter()
            .copied()
            .find(|variant| variant.raw() == raw)
            .ok_or_else(|| {
                let expected: Vec<String> = allowed
                    .iter()
                    .map(|variant| format!("{} ({})", variant.c_name(), variant.raw()))
                    .collect();
                Failure::invalid(format!(
                    "`{field}` is {raw}: expected {}",
                    expected.join(" or ")
                ))
            })
    }
}

/// Implements [`CEnum`] for a fieldless `#[repr(u32)]` enum from the list of its variants:
/// `checked_c_enum!(mt_integration, [Poisson, FrankotChellappa]);`.
macro_rules! checked_c_enum {
    ($name:ident, [$($variant:ident),+ $(,)?]) => {
        impl $crate::c_enum::CEnum for $name {
            const NAME: &'static str = stringify!($name);
            const VARIANTS: &'static [Self] = &[$($name::$variant),+];

            fn variant_name(self) -> &'static str {
                // Exhaustive, so a variant added to the enum but not to the list does not compile.
                match self {
                    $($name::$variant => stringify!($variant),)+
                }
            }

            fn raw(self) -> u32 {
                self as u32
            }
        }
    };
}
pub(crate) use checked_c_enum;

/// `name` in SCREAMING_SNAKE_CASE with the word boundaries of cbindgen's rule (the `heck`
/// crate's): at every non-alphanumeric character, before an upper-case letter that follows a
/// lower-case one, and before the last capital of an acronym followed by lower case (`HTTPServer`
/// → `HTTP_SERVER`). Digits join the word they are in (`U16`).
fn screaming_snake(name: &str) -> String {
    #[derive(PartialEq)]
    enum Case {
        None,
        Lower,
        Upper,
    }
    let mut words = Vec::new();
    for part in name.split(|c: char| !c.is_alphanumeric()) {
        let chars: Vec<char> = part.chars().collect();
        let mut word = String::new();
        // The case of the last cased character of the current word.
        let mut case = Case::None;
        for (i, &c) in chars.iter().enumerate() {
            let next_is_lower = chars.get(i + 1).is_some_and(|n| n.is_lowercase());
            if c.is_uppercase() && (case == Case::Lower || (case == Case::Upper && next_is_lower)) {
                words.push(std::mem::take(&mut word));
            }
            word.extend(c.to_uppercase());
            if c.is_lowercase() {
                case = Case::Lower;
            } else if c.is_uppercase() {
                case = Case::Upper;
            }
        }
        if !word.is_empty() {
            words.push(word);
        }
    }
    words.join("_")
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::{
        mt_axis, mt_blend_method, mt_camera_fault, mt_encoding, mt_form, mt_grow_method,
        mt_integration, mt_library_format, mt_light_model, mt_map, mt_mapping,
        mt_normal_convention, mt_pixel_type, mt_ring_fault,
    };

    fn constants<E: CEnum>() -> impl Iterator<Item = (String, u32)> {
        E::VARIANTS.iter().map(|v| (v.c_name(), v.raw()))
    }

    /// The derived names and values are exactly the header's enum constants, so the naming rule
    /// is cbindgen's and no checked enum is missing.
    #[test]
    fn names_and_values_are_the_headers() {
        let header = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../include/microtexture.h"),
        )
        .expect("include/microtexture.h");
        let in_header: BTreeMap<String, u32> = header
            .lines()
            .filter_map(|line| {
                let (name, value) = line.trim().strip_suffix(',')?.split_once(" = ")?;
                Some((name.to_owned(), value.parse().ok()?))
            })
            // mt_status is only returned, never read from the caller.
            .filter(|(name, _)| !name.starts_with("MT_STATUS_"))
            .collect();
        let derived: BTreeMap<String, u32> = constants::<mt_pixel_type>()
            .chain(constants::<mt_encoding>())
            .chain(constants::<mt_light_model>())
            .chain(constants::<mt_normal_convention>())
            .chain(constants::<mt_map>())
            .chain(constants::<mt_integration>())
            .chain(constants::<mt_ring_fault>())
            .chain(constants::<mt_camera_fault>())
            .chain(constants::<mt_form>())
            .chain(constants::<mt_grow_method>())
            .chain(constants::<mt_blend_method>())
            .chain(constants::<mt_mapping>())
            .chain(constants::<mt_axis>())
            .chain(constants::<mt_library_format>())
            .chain(constants::<crate::reflectance::mt_reflectance_map>())
            .collect();
        assert_eq!(derived, in_header);
    }

    #[test]
    fn words_split_as_in_cbindgen() {
        assert_eq!(
            screaming_snake("mt_ring_fault_ErrorOnLed"),
            "MT_RING_FAULT_ERROR_ON_LED"
        );
        assert_eq!(screaming_snake("mt_pixel_type_U16"), "MT_PIXEL_TYPE_U16");
        assert_eq!(screaming_snake("HTTPServer2Go"), "HTTP_SERVER2_GO");
    }

    #[test]
    fn an_unknown_value_lists_the_allowed_ones() {
        assert!(matches!(
            mt_integration::from_raw(1, "options.integration"),
            Ok(mt_integration::FrankotChellappa)
        ));
        assert!(matches!(
            mt_integration::from_raw(3, "options.integration"),
            Ok(mt_integration::Bilateral)
        ));
        let Err(failure) = mt_integration::from_raw(4, "options.integration") else {
            panic!("4 is no mt_integration");
        };
        assert_eq!(
            failure.message,
            "`options.integration` is 4: expected MT_INTEGRATION_POISSON (0) or MT_INTEGRATION_FRANKOT_CHELLAPPA (1) or MT_INTEGRATION_WEIGHTED_POISSON (2) or MT_INTEGRATION_BILATERAL (3)"
        );
        let allowed = [mt_encoding::Srgb, mt_encoding::Linear];
        let Err(failure) = mt_encoding::from_raw_among(0, "desc.encoding", &allowed) else {
            panic!("FROM_CAPTURE is not allowed");
        };
        assert_eq!(
            failure.message,
            "`desc.encoding` is 0: expected MT_ENCODING_SRGB (1) or MT_ENCODING_LINEAR (2)"
        );
    }
}
