//! Fixed-length arrays in TOML files: serde's own arrays take the first `N`
//! elements of a longer list and drop the rest silently
//! (`rotation_deg = [0, 0, 45]` lost its 45), so every file format of the
//! project reads them through these.

use serde::Deserialize;

/// An array that must have exactly `N` numbers.
pub fn exactly<'de, D, const N: usize>(d: D) -> Result<[f64; N], D::Error>
where
    D: serde::Deserializer<'de>,
{
    let v: Vec<f64> = Vec::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| serde::de::Error::custom(format!("expected exactly {N} numbers, found {n}")))
}

/// [`exactly`] for an optional array.
pub fn exactly_opt<'de, D, const N: usize>(d: D) -> Result<Option<[f64; N]>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    #[derive(Deserialize)]
    struct Wrap<const M: usize>(#[serde(deserialize_with = "exactly")] [f64; M]);
    Ok(Option::<Wrap<N>>::deserialize(d)?.map(|w| w.0))
}
