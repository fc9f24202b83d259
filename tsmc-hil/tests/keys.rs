//! Every row of the key table refuses a bad value of each kind its rule forbids, by
//! its name, through both ways a value arrives: an override (`--set`, Python's
//! `with_`) and the user's own scenario file. The bad values are made from each row's
//! rule, so a row added later is tested without a line here.

use std::path::Path;

use tsmc_hil::scenario::keys::{Rule, KEYS, TABLE_VALUED};
use tsmc_hil::Scenario;

/// Values the row's rule refuses (as TOML), each with what it exercises.
fn bad_values(rule: Rule) -> Vec<(&'static str, String)> {
    let mut v: Vec<(&'static str, String)> = Vec::new();
    let num = tsmc_hil::scenario::keys::toml_f64;
    let numeric = |v: &mut Vec<(&'static str, String)>| {
        v.push(("text", "\"abc\"".into()));
        v.push(("a flag", "true".into()));
        v.push(("NaN", "nan".into()));
        v.push(("inf", "inf".into()));
    };
    match rule {
        Rule::Positive => {
            numeric(&mut v);
            v.push(("zero", "0.0".into()));
            v.push(("negative", "-1.0".into()));
        }
        Rule::NonNegative => {
            numeric(&mut v);
            v.push(("negative", "-1.0".into()));
        }
        Rule::Finite => numeric(&mut v),
        Rule::Magnitude(m) => {
            numeric(&mut v);
            v.push(("beyond the magnitude", num(2.0 * m)));
            v.push(("beyond it, negative", num(-2.0 * m)));
        }
        Rule::Range(lo, hi) => {
            numeric(&mut v);
            v.push(("below the range", num(lo - (hi - lo) - 1.0)));
            v.push(("above the range", num(hi + (hi - lo) + 1.0)));
        }
        Rule::PositiveAtMost(m) => {
            numeric(&mut v);
            v.push(("zero", "0.0".into()));
            v.push(("above the bound", num(2.0 * m)));
        }
        Rule::AtLeast(n) => {
            v.push(("text", "\"abc\"".into()));
            v.push(("a fraction", format!("{}.5", n + 1)));
            v.push(("negative", "-1".into()));
            if n > 0 {
                v.push(("below the least", (n - 1).to_string()));
            }
        }
        Rule::Any => {
            v.push(("text", "\"abc\"".into()));
            v.push(("a fraction", "1.5".into()));
            v.push(("negative", "-1".into()));
        }
        Rule::Choice(_) => {
            v.push(("not a choice", "\"no-such-choice\"".into()));
            v.push(("a number", "1".into()));
        }
        Rule::Text => v.push(("a number", "1".into())),
        Rule::Flag => {
            v.push(("a number", "1".into()));
            v.push(("text", "\"yes\"".into()));
        }
    }
    v
}

/// The scenarios a key is tried on: the two-link arm, a planar chain and a URDF arm
/// (a key of one arm's table is still refused by its rule on the others).
type Base = (&'static str, String, std::path::PathBuf);

fn scenarios() -> Vec<Base> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    ["section4.toml", "three_link.toml", "panda.toml"]
        .into_iter()
        .map(|f| {
            (
                f,
                std::fs::read_to_string(root.join(f)).unwrap(),
                root.join(f),
            )
        })
        .collect()
}

/// Whether `e` names `key` (the key itself, or one of its entries `key[i]`).
fn names(e: &tsmc_hil::ScenarioError, key: &str) -> bool {
    e.field
        .as_deref()
        .is_some_and(|f| f == key || f.starts_with(&format!("{key}[")))
        || e.message.contains(&format!("`{key}`"))
}

#[test]
fn every_row_refuses_a_bad_value_of_each_kind_by_name() {
    let scenarios = scenarios();
    let mut tried = 0;
    for row in KEYS {
        if TABLE_VALUED.contains(&row.key) {
            continue; // a table of entries, each checked as `key.entry` (tests/urdf.rs)
        }
        // a planar link's row (`arm.links.mass`) is set on the first link of a chain
        let (key, on): (String, Vec<_>) = match row.key.strip_prefix("arm.links.") {
            Some(field) => (
                format!("arm.links[0].{field}"),
                scenarios
                    .iter()
                    .filter(|s| s.0 == "three_link.toml")
                    .collect(),
            ),
            None => (row.key.to_owned(), scenarios.iter().collect()),
        };
        for (kind, value) in bad_values(row.rule) {
            for (file, text, path) in &on {
                // as an override
                let o = format!("{key}={value}");
                let s = Scenario::load(Some(path), std::slice::from_ref(&o));
                let e = s.expect_err(&format!("{file}: --set {o} ({kind}) was accepted"));
                assert!(names(&e, &key), "{file}: --set {o} ({kind}): {e}");
                assert!(!e.to_string().contains("TOML parse error"), "{o}: {e}");
                // in the user's own file: the key's table entry replaced
                let mut table: toml::Table = toml::from_str(text).unwrap();
                // (a URDF named relative to its scenario file: made absolute, as the
                // text is parsed here without the file's folder)
                if let Some(toml::Value::String(u)) = table
                    .get_mut("arm")
                    .and_then(|a| a.as_table_mut())
                    .and_then(|a| a.get_mut("urdf"))
                {
                    *u = path.parent().unwrap().join(&*u).display().to_string();
                }
                let mut at = &mut table;
                let parts: Vec<&str> = row.key.split('.').collect();
                for p in &parts[..parts.len() - 1] {
                    let next = at
                        .entry(p.to_string())
                        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                    at = match next {
                        toml::Value::Array(links) => links[0].as_table_mut().unwrap(),
                        other => other.as_table_mut().unwrap(),
                    };
                }
                let parsed: toml::Table = toml::from_str(&format!("x = {value}")).unwrap();
                at.insert(parts[parts.len() - 1].to_owned(), parsed["x"].clone());
                let written = toml::to_string(&table).unwrap();
                let e = Scenario::parse(&written, &[]).expect_err(&format!(
                    "{file}: {key} = {value} ({kind}) in the file was accepted"
                ));
                assert!(
                    names(&e, &key),
                    "{file}: {key} = {value} ({kind}) in the file: {e}"
                );
                // and where: the line of the user's file that sets it
                let line: usize = e
                    .message
                    .rsplit_once("(line ")
                    .and_then(|(_, l)| l.split(' ').next()?.parse().ok())
                    .unwrap_or_else(|| panic!("{file}: {key} = {value}: no line in {e}"));
                let last = key.rsplit('.').next().unwrap();
                let at = written.lines().nth(line - 1).unwrap_or("");
                assert!(
                    at.trim_start().starts_with(last),
                    "{key}: line {line} is `{at}`"
                );
                assert!(!e.message.contains("TOML parse error"), "{key}: {e}");
                tried += 1;
            }
        }
    }
    // every row, each kind, three arms: a table that lost its rows would pass vacuously
    assert!(tried > 3 * KEYS.len(), "{tried} cases");
}
