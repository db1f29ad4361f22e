//! Dotted-key overrides (`--set tracker.association=jpda`) applied to the TOML
//! tree before it is deserialized, so an override is checked exactly like the
//! same key written in the file.

use crate::error::ScenarioError;
use toml::{Table, Value};

/// Split `key=value`, as given on the command line. An index may be written
/// `targets[2].rcs_dbsm` (as errors print it) or `targets.2.rcs_dbsm`; the
/// key comes back in the dotted form.
pub fn parse_override(arg: &str) -> Result<(String, String), ScenarioError> {
    let (k, v) = arg.split_once('=').ok_or_else(|| ScenarioError::Override {
        arg: arg.to_string(),
        message: "expected key=value".into(),
    })?;
    let bad = |m: &str| ScenarioError::Override {
        arg: arg.to_string(),
        message: m.into(),
    };
    let k = dotted_key(k.trim())
        .ok_or_else(|| bad("an index must be a number in brackets, e.g. targets[2].rcs_dbsm"))?;
    if k.is_empty() || k.split('.').any(|p| p.is_empty()) {
        return Err(bad(
            "the key must be dotted names like tracker.gate or targets[2].rcs_dbsm",
        ));
    }
    Ok((k, v.trim().to_string()))
}

/// `targets[2].x` -> `targets.2.x`; `None` when a bracket is unbalanced or
/// holds anything but digits.
pub fn dotted_key(key: &str) -> Option<String> {
    let mut out = String::with_capacity(key.len());
    let mut rest = key;
    while let Some(open) = rest.find('[') {
        out.push_str(&rest[..open]);
        let close = rest[open..].find(']')? + open;
        let idx = &rest[open + 1..close];
        if idx.is_empty() || !idx.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        out.push('.');
        out.push_str(idx);
        rest = &rest[close + 1..];
    }
    if rest.contains(']') {
        return None;
    }
    out.push_str(rest);
    Some(out)
}

/// Parse an override value as a TOML literal (`4`, `true`, `0.5`, `[1, 2]`,
/// `"x"`), falling back to a bare string (`jpda`).
pub fn parse_value(text: &str) -> Value {
    let doc = format!("v = {text}");
    match doc.parse::<Table>() {
        Ok(mut t) => t.remove("v").unwrap_or(Value::String(text.to_string())),
        Err(_) => Value::String(text.to_string()),
    }
}

/// Set `key` (dotted, e.g. `detector.pfa` or `targets.0.rcs_dbsm`) in `root`.
pub fn apply(root: &mut Table, key: &str, value: Value) -> Result<(), ScenarioError> {
    let err = |m: String| ScenarioError::Override {
        arg: key.to_string(),
        message: m,
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur: &mut Value = root
        .entry(parts[0].to_string())
        .or_insert_with(|| Value::Table(Table::new()));
    for part in &parts[1..] {
        cur = match cur {
            Value::Table(t) => t
                .entry(part.to_string())
                .or_insert_with(|| Value::Table(Table::new())),
            Value::Array(a) => {
                let i: usize = part
                    .parse()
                    .map_err(|_| err(format!("`{part}` must be an index into an array")))?;
                let n = a.len();
                a.get_mut(i)
                    .ok_or_else(|| err(format!("index {i} out of range (array has {n})")))?
            }
            _ => {
                return Err(err(format!(
                    "`{part}` goes below a value that is not a table"
                )))
            }
        };
    }
    *cur = value;
    Ok(())
}

/// One `--set` override: its dotted key, its value and the text it was given as.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted key (`targets.2.rcs_dbsm`, `eval.oracle`).
    pub key: String,
    /// The value, as a TOML literal or a bare string.
    pub value: Value,
    /// The argument as given (trimmed), for run names and manifests.
    pub text: String,
}

/// Every `--set` override of a command, parsed once, in the order given
/// (a later key wins). Serialized as the list of the texts as given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides(Vec<Override>);

impl Overrides {
    /// Parse `key=value` arguments; the error names the first bad one.
    pub fn parse<S: AsRef<str>>(args: &[S]) -> Result<Overrides, ScenarioError> {
        args.iter()
            .map(|a| {
                let a = a.as_ref();
                let (key, v) = parse_override(a)?;
                Ok(Override {
                    key,
                    value: parse_value(&v),
                    text: a.trim().to_string(),
                })
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Overrides)
    }

    /// The overrides in order.
    pub fn iter(&self) -> std::slice::Iter<'_, Override> {
        self.0.iter()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// The arguments as given, in order.
    pub fn texts(&self) -> Vec<String> {
        self.0.iter().map(|o| o.text.clone()).collect()
    }

    /// These overrides followed by `later` (whose keys win).
    pub fn then(&self, later: &Overrides) -> Overrides {
        Overrides(self.0.iter().chain(later.0.iter()).cloned().collect())
    }

    /// The overrides whose key satisfies `keep`, in order.
    pub fn filter(&self, keep: impl Fn(&str) -> bool) -> Overrides {
        Overrides(self.0.iter().filter(|o| keep(&o.key)).cloned().collect())
    }

    /// The first override whose key's first section is not one of
    /// `sections` (`tracker`, `eval`, ...).
    pub fn outside(&self, sections: &[&str]) -> Option<&Override> {
        self.0
            .iter()
            .find(|o| !sections.contains(&o.key.split('.').next().unwrap_or_default()))
    }
}

impl serde::Serialize for Overrides {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.iter().map(|o| &o.text))
    }
}

impl<'de> serde::Deserialize<'de> for Overrides {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let texts = Vec::<String>::deserialize(d)?;
        Overrides::parse(&texts).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_as_toml_or_fall_back_to_strings() {
        assert_eq!(parse_value("4"), Value::Integer(4));
        assert_eq!(parse_value("true"), Value::Boolean(true));
        assert_eq!(parse_value("jpda"), Value::String("jpda".into()));
        assert_eq!(parse_value("\"3d\""), Value::String("3d".into()));
    }

    #[test]
    fn nested_and_indexed_keys() {
        let mut t: Table = "[tracker]\ngate = 20.0\n[[targets]]\nname = \"a\"\n"
            .parse()
            .unwrap();
        apply(&mut t, "tracker.gate", Value::Float(9.0)).unwrap();
        apply(&mut t, "targets.0.name", Value::String("b".into())).unwrap();
        assert_eq!(t["tracker"]["gate"].as_float(), Some(9.0));
        assert_eq!(t["targets"][0]["name"].as_str(), Some("b"));
        assert!(apply(&mut t, "targets.3.name", Value::Integer(1)).is_err());
        assert!(parse_override("novalue").is_err());
        assert_eq!(
            parse_override("targets[2].rcs_dbsm=-20").unwrap().0,
            "targets.2.rcs_dbsm"
        );
        assert_eq!(dotted_key("a[1][2].b").as_deref(), Some("a.1.2.b"));
        assert!(parse_override("targets[x].a=1").is_err());
        assert!(parse_override("targets[1.a=1").is_err());
        assert!(parse_override("a..b=1").is_err());
    }

    #[test]
    fn overrides_parse_once_and_keep_their_text() {
        let o = Overrides::parse(&[
            " tracker.gate=9 ",
            "eval.oracle=own",
            "targets[1].rcs_dbsm=-20",
        ])
        .unwrap();
        assert_eq!(o.len(), 3);
        assert_eq!(
            o.texts(),
            [
                "tracker.gate=9",
                "eval.oracle=own",
                "targets[1].rcs_dbsm=-20"
            ]
        );
        let keys: Vec<&str> = o.iter().map(|x| x.key.as_str()).collect();
        assert_eq!(keys, ["tracker.gate", "eval.oracle", "targets.1.rcs_dbsm"]);
        assert_eq!(o.iter().next().unwrap().value, Value::Integer(9));
        assert_eq!(
            o.outside(&["tracker", "eval"]).unwrap().key,
            "targets.1.rcs_dbsm"
        );
        assert_eq!(
            o.filter(|k| k.starts_with("eval.")).texts(),
            ["eval.oracle=own"]
        );
        let both = o.then(&Overrides::parse(&["tracker.gate=4"]).unwrap());
        assert_eq!(both.len(), 4);
        let json = serde_json::to_string(&both).unwrap();
        assert_eq!(serde_json::from_str::<Overrides>(&json).unwrap(), both);
        let e = Overrides::parse(&["tracker.gate=1", "nokey"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`nokey`"), "{e}");
    }
}
