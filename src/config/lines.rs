//! Where a key is in a TOML file: the line of a dotted key (`queues.imu`, `init.v_n_mps[0]`),
//! so that a value that parses but is out of its domain is reported with its line.

/// 1-based line of the value of `dotted` in `text`, if the key is there.
pub fn key_line(text: &str, dotted: &str) -> Option<usize> {
    let parsed = toml::de::DeTable::parse(text).ok()?;
    let mut table = parsed.get_ref();
    let parts: Vec<&str> = dotted
        .split('.')
        .map(|p| p.split('[').next().unwrap_or(p))
        .collect();
    let (last, path) = parts.split_last()?;
    for p in path {
        let (_, v) = table.iter().find(|(k, _)| k.get_ref().as_ref() == *p)?;
        match v.get_ref() {
            toml::de::DeValue::Table(t) => table = t,
            _ => return None,
        }
    }
    let (_, v) = table.iter().find(|(k, _)| k.get_ref().as_ref() == *last)?;
    let start = v.span().start;
    Some(text[..start.min(text.len())].matches('\n').count() + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_keys_and_array_elements() {
        let text = "# comment\n[a]\nx = 1\n\n[b.c]\ny = [1.0,\n  2.0]\n";
        assert_eq!(key_line(text, "a.x"), Some(3));
        assert_eq!(key_line(text, "b.c.y"), Some(6));
        assert_eq!(key_line(text, "b.c.y[1]"), Some(6));
        assert_eq!(key_line(text, "a.z"), None);
        assert_eq!(key_line(text, "nope.x"), None);
    }
}
