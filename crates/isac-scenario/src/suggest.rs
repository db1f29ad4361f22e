//! "Did you mean": a field typo names the nearest known field instead of
//! listing every field of its section.

/// Edit distance (insertions, deletions, substitutions; a swap of two
/// neighbours counts one), over chars.
fn distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let sub = d[i - 1][j - 1] + usize::from(a[i - 1] != b[j - 1]);
            let mut best = sub.min(d[i - 1][j] + 1).min(d[i][j - 1] + 1);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = best;
        }
    }
    d[a.len()][b.len()]
}

/// The known name nearest `typo`, when it is near enough to be the one
/// meant (at most a third of its length away, and at least one edit).
pub(crate) fn nearest<'a>(typo: &str, known: &[&'a str]) -> Option<&'a str> {
    let limit = (typo.chars().count() / 3).max(1);
    known
        .iter()
        .map(|k| (distance(typo, k), *k))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k)
}

/// serde's `unknown field `x`, expected one of `a`, `b`, ...` with the
/// list replaced by the nearest field when one is near; other messages
/// unchanged.
pub(crate) fn did_you_mean(message: &str) -> String {
    let Some(rest) = message.strip_prefix("unknown field `") else {
        return message.to_string();
    };
    let Some((typo, list)) = rest.split_once("`, expected one of ") else {
        return message.to_string();
    };
    let known: Vec<&str> = list.split(", ").map(|k| k.trim_matches('`')).collect();
    match nearest(typo, &known) {
        Some(k) => format!("unknown field `{typo}`; did you mean `{k}`?"),
        None => message.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_typo_names_the_field_meant() {
        let m = "unknown field `carier_hz`, expected one of `carrier_hz`, `scs_hz`, `comb`";
        assert_eq!(
            did_you_mean(m),
            "unknown field `carier_hz`; did you mean `carrier_hz`?"
        );
        let swap = "unknown field `cmob`, expected one of `carrier_hz`, `comb`";
        assert_eq!(
            did_you_mean(swap),
            "unknown field `cmob`; did you mean `comb`?"
        );
        // Nothing near: the list stays.
        let far = "unknown field `zzz`, expected one of `carrier_hz`, `comb`";
        assert_eq!(did_you_mean(far), far);
        assert_eq!(did_you_mean("invalid type: string"), "invalid type: string");
        assert_eq!(distance("kitten", "sitting"), 3);
    }
}
