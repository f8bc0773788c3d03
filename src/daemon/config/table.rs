//! Reading one section of a TOML file into its type with errors that name the key and its
//! line: serde's messages say what is wrong but, once a section has been split off the file,
//! not where; [`section`] finds the offending key by reading the section's keys one at a time.

use serde::de::DeserializeOwned;

use super::ConfigFileError;

/// Deserialises `table` (the section at dotted path `path` of `text`) into `T`.
///
/// Every key of `T` must be optional (the daemon's sections are), so that a table holding a
/// single key is a valid `T` unless that key is wrong: on failure the first key that fails on
/// its own is reported with its line; if every key passes alone (a rule across keys), the
/// section itself is.
pub fn section<T: DeserializeOwned>(
    table: &toml::Table,
    path: &str,
    text: &str,
    file: &str,
) -> Result<T, ConfigFileError> {
    let err = match toml::Value::Table(table.clone()).try_into::<T>() {
        Ok(v) => return Ok(v),
        Err(e) => e,
    };
    for (k, v) in table {
        let mut one = toml::Table::new();
        one.insert(k.clone(), v.clone());
        if let Err(e) = toml::Value::Table(one).try_into::<T>() {
            let key = join(path, k);
            return Err(ConfigFileError::at(text, file, &key, clean(&e.to_string())));
        }
    }
    Err(ConfigFileError::at(
        text,
        file,
        path,
        clean(&err.to_string()),
    ))
}

/// `path.key`, or `key` at the top level.
pub fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

/// serde's message on one line, without toml's trailing newline.
fn clean(msg: &str) -> String {
    msg.trim().replace('\n', " ")
}

/// Removes `key` from `table` and returns it as a table (absent: empty); a value that is not a
/// table is an error at `path.key`.
pub fn take_table(
    table: &mut toml::Table,
    path: &str,
    key: &str,
    text: &str,
    file: &str,
) -> Result<Option<toml::Table>, ConfigFileError> {
    match table.remove(key) {
        None => Ok(None),
        Some(toml::Value::Table(t)) => Ok(Some(t)),
        Some(other) => Err(ConfigFileError::at(
            text,
            file,
            &join(path, key),
            format!("must be a table, found {}", other.type_str()),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct S {
        a: Option<f64>,
        b: Option<u32>,
    }

    fn read(text: &str) -> Result<S, ConfigFileError> {
        let mut t: toml::Table = text.parse().unwrap();
        let s = take_table(&mut t, "", "s", text, "f.toml")?.unwrap_or_default();
        section(&s, "s", text, "f.toml")
    }

    #[test]
    fn the_failing_key_is_named_with_its_line() {
        assert_eq!(
            read("[s]\na = 1.5\nb = 2\n").unwrap(),
            S {
                a: Some(1.5),
                b: Some(2)
            }
        );
        let e = read("[s]\na = 1.5\n\nb = \"two\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("f.toml:4: s.b: "), "{e}");
        let e = read("[s]\nc = 1\n").unwrap_err().to_string();
        assert!(e.starts_with("f.toml:2: s.c: unknown field `c`"), "{e}");
        let e = read("s = 3\n").unwrap_err().to_string();
        assert!(e.starts_with("f.toml:1: s: must be a table"), "{e}");
    }
}
