//! "Did you mean": the name a typo meant, among a list of names.

/// The name among `names` within a few edits of `name` (at most 1 per 4 characters, and at
/// least 2), the nearest if several are.
pub(crate) fn nearest(
    name: &str,
    names: impl IntoIterator<Item = &'static str>,
) -> Option<&'static str> {
    let allowed = (name.chars().count() / 4).max(2);
    names
        .into_iter()
        .map(|p| (p, edit_distance(name, p)))
        .filter(|&(_, d)| d <= allowed)
        .min_by_key(|&(_, d)| d)
        .map(|(p, _)| p)
}

/// The Levenshtein distance between `a` and `b`, in characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_and_suggestions() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(
            nearest("tether-pairs", ["tether-pair", "cycle-pair"]),
            Some("tether-pair")
        );
        assert_eq!(nearest("xyz", ["tether-pair"]), None);
    }
}
