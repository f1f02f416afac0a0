//! Counts (modes, points, samples, degrees, seeds) read as JSON Schema's `integer`: a whole
//! number, written `5` or `5.0` (JSON Schema counts an integral float as an integer, and
//! generated JSON often writes one); `5.5`, `-1` and anything else are refused as "a whole
//! number". Used with `#[serde(deserialize_with = …)]`; the schema stays `integer`.

use serde::de::{self, Deserializer, Unexpected, Visitor};
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;

/// What a count must be, as the messages say it.
const WHOLE: &str = "a whole number";

struct CountVisitor<T>(PhantomData<T>);

impl<T: TryFrom<u64>> Visitor<'_> for CountVisitor<T> {
    type Value = T;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(WHOLE)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<T, E> {
        T::try_from(v)
            .map_err(|_| E::invalid_value(Unexpected::Unsigned(v), &"a smaller whole number"))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<T, E> {
        match u64::try_from(v) {
            Ok(u) => self.visit_u64(u),
            Err(_) => Err(E::invalid_value(
                Unexpected::Signed(v),
                &"a whole number ≥ 0",
            )),
        }
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<T, E> {
        // 2^64 is the first float past u64::MAX; below it an integral float converts exactly
        if v.fract() == 0.0 && (0.0..18_446_744_073_709_551_616.0).contains(&v) {
            self.visit_u64(v as u64)
        } else {
            Err(E::invalid_value(Unexpected::Float(v), &self))
        }
    }
}

/// A count: `5` or `5.0`.
pub(crate) fn count<'de, D: Deserializer<'de>, T: TryFrom<u64>>(d: D) -> Result<T, D::Error> {
    d.deserialize_any(CountVisitor(PhantomData))
}

/// One count inside an array or an option.
#[derive(Serialize, Deserialize)]
#[serde(transparent)]
struct Count(#[serde(deserialize_with = "count")] usize);

/// An optional count.
pub(crate) fn option<'de, D: Deserializer<'de>>(d: D) -> Result<Option<usize>, D::Error> {
    Ok(Option::<Count>::deserialize(d)?.map(|c| c.0))
}

/// An optional array of counts.
pub(crate) fn option_list<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<usize>>, D::Error> {
    Ok(Option::<Vec<Count>>::deserialize(d)?.map(|v| v.into_iter().map(|c| c.0).collect()))
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;

    #[derive(Deserialize, Debug)]
    struct S {
        #[serde(deserialize_with = "super::count")]
        n: usize,
        #[serde(default, deserialize_with = "super::option")]
        o: Option<usize>,
        #[serde(default, deserialize_with = "super::option_list")]
        l: Option<Vec<usize>>,
        #[serde(default, deserialize_with = "super::count")]
        seed: u64,
    }

    fn parse(s: &str) -> Result<S, String> {
        serde_json::from_str(s).map_err(|e| e.to_string())
    }

    #[test]
    fn integral_floats_are_counts() {
        let s = parse(r#"{"n": 5.0, "o": 3.0, "l": [0, 1.0, 2], "seed": 1e3}"#).unwrap();
        assert_eq!(
            (s.n, s.o, s.l, s.seed),
            (5, Some(3), Some(vec![0, 1, 2]), 1000)
        );
        let s = parse(r#"{"n": 7, "o": null}"#).unwrap();
        assert_eq!((s.n, s.o, s.l, s.seed), (7, None, None, 0));
        // the largest u64 below 2^64 that a float holds, exactly
        let s = parse(r#"{"n": 1, "seed": 18446744073709549568.0}"#).unwrap();
        assert_eq!(s.seed, u64::MAX - 2047);
    }

    #[test]
    fn everything_else_is_not_a_whole_number() {
        for (text, says) in [
            (
                r#"{"n": 5.5}"#,
                "floating point `5.5`, expected a whole number",
            ),
            (r#"{"n": -1}"#, "integer `-1`, expected a whole number ≥ 0"),
            (
                r#"{"n": -2.0}"#,
                "floating point `-2.0`, expected a whole number",
            ),
            (r#"{"n": "5"}"#, "string \"5\", expected a whole number"),
            (
                r#"{"n": 1, "l": [1, 0.5]}"#,
                "floating point `0.5`, expected a whole number",
            ),
            (r#"{"n": 1.8446744073709552e19}"#, "expected a whole number"),
            (
                r#"{"n": 1, "o": true}"#,
                "boolean `true`, expected a whole number",
            ),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.contains(says), "{text}: {e}");
        }
    }
}
