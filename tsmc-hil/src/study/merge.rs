//! `tsmc-hil sweep merge DIR`: the part files of a sharded study into the one
//! `sweep.csv` an unsharded study writes (same bytes), after checking that every run
//! index is there exactly once.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::design::Design;
use super::stats::StudyStats;
use super::sweep::{read_keyed, write_keyed_rows, SweepId, SweepRow};
use crate::Error;

/// A merged study.
#[derive(Debug, Clone)]
pub struct Merged {
    /// Every run, in index order.
    pub rows: Vec<SweepRow>,
    /// The study's design.
    pub design: Design,
    /// The study's identity (state `complete`, no shard).
    pub id: SweepId,
    /// The part files read.
    pub parts: Vec<PathBuf>,
    /// The merged file written.
    pub csv: PathBuf,
    /// The study's statistics.
    pub stats: StudyStats,
}

/// At most this many indices are listed in an error (the count is always given).
const LISTED: usize = 20;

fn list(v: &[usize]) -> String {
    let shown: Vec<String> = v.iter().take(LISTED).map(usize::to_string).collect();
    let more = if v.len() > LISTED {
        format!(" and {} more", v.len() - LISTED)
    } else {
        String::new()
    };
    format!("{}{more}", shown.join(", "))
}

/// Merges the parts `{stem}.part-K-of-N.csv` (with their `.json` sidecars) in `dir`
/// into `{stem}.csv` and `{stem}.json`. Refused, naming what is wrong, when the parts
/// describe different studies, a part is missing or not complete (interrupted: run it
/// again with `--resume`), or a run index is missing or present twice.
pub fn merge(dir: &Path, stem: &str) -> Result<Merged, Error> {
    let io = |p: &Path, e: &dyn std::fmt::Display| Error::Output(format!("{}: {e}", p.display()));
    let prefix = format!("{stem}.part-");
    let mut parts: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| io(dir, &e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".csv"))
        })
        .collect();
    parts.sort();
    if parts.is_empty() {
        return Err(Error::Output(format!(
            "{}: no part files {prefix}K-of-N.csv to merge",
            dir.display()
        )));
    }
    let mut first: Option<SweepId> = None;
    let mut shards_seen: BTreeMap<usize, PathBuf> = BTreeMap::new();
    let mut count: Vec<u32> = Vec::new();
    let mut rows: Vec<SweepRow> = Vec::new();
    let mut unfinished: Vec<(usize, String)> = Vec::new();
    for csv in &parts {
        let side = csv.with_extension("json");
        let id: SweepId = std::fs::read_to_string(&side)
            .map_err(|e| io(&side, &e))
            .and_then(|t| serde_json::from_str(&t).map_err(|e| io(&side, &e)))?;
        let shard = id.shard.ok_or_else(|| {
            Error::Output(format!("{}: not a part file (no shard)", side.display()))
        })?;
        if let Some(f) = &first {
            if f.hash != id.hash || f.shard.map(|s| s.n) != Some(shard.n) {
                return Err(Error::Output(format!(
                    "{} is a part of another study (hash {} of {} parts, against {} of {}): merge the parts of one study (a task run again without its share named runs the whole study as 1 part: remove that part and run the share with --shard K/N)",
                    csv.display(),
                    id.hash,
                    shard.n,
                    f.hash,
                    f.shard.map_or(0, |s| s.n)
                )));
            }
        } else {
            count = vec![0; id.runs];
            first = Some(id.clone());
        }
        if id.state != "complete" {
            // listed with the missing parts below: every share to run again at once
            unfinished.push((shard.k, id.state.clone()));
            shards_seen.insert(shard.k, csv.clone());
            continue;
        }
        if let Some(other) = shards_seen.insert(shard.k, csv.clone()) {
            return Err(Error::Output(format!(
                "part {}/{} twice: {} and {}",
                shard.k,
                shard.n,
                other.display(),
                csv.display()
            )));
        }
        let design = id
            .design
            .clone()
            .ok_or_else(|| Error::Output(format!("{}: no design recorded", side.display())))?;
        for r in read_keyed(csv, &design.keys())? {
            match count.get_mut(r.index) {
                Some(c) => *c += 1,
                None => {
                    return Err(Error::Output(format!(
                        "{}: run index {} is outside the study's {} runs",
                        csv.display(),
                        r.index,
                        id.runs
                    )))
                }
            }
            rows.push(r);
        }
    }
    let Some(mut id) = first else {
        return Err(Error::Output("no parts".into()));
    };
    let n = id.shard.map_or(1, |s| s.n);
    let missing_parts: Vec<usize> = (0..n).filter(|k| !shards_seen.contains_key(k)).collect();
    if !missing_parts.is_empty() || !unfinished.is_empty() {
        let mut to_run: Vec<usize> = missing_parts.clone();
        to_run.extend(unfinished.iter().map(|(k, _)| *k));
        to_run.sort_unstable();
        let mut why = Vec::new();
        if !missing_parts.is_empty() {
            why.push(format!(
                "{} of {n} parts missing: {}",
                missing_parts.len(),
                list(&missing_parts)
            ));
        }
        for (k, state) in &unfinished {
            why.push(format!("part {k}/{n} is {state}"));
        }
        return Err(Error::Output(format!(
            "the study is not complete ({}): run shares {} of {n} again, each with \
             --shard K/{n} --resume (a part keeps the runs it finished), then merge",
            why.join("; "),
            list(&to_run)
        )));
    }
    let missing: Vec<usize> = (0..count.len()).filter(|&i| count[i] == 0).collect();
    let twice: Vec<usize> = (0..count.len()).filter(|&i| count[i] > 1).collect();
    if !twice.is_empty() {
        return Err(Error::Output(format!(
            "{} run index(es) present more than once: {}",
            twice.len(),
            list(&twice)
        )));
    }
    if !missing.is_empty() {
        return Err(Error::Output(format!(
            "{} run index(es) missing: {}",
            missing.len(),
            list(&missing)
        )));
    }
    rows.sort_by_key(|r| r.index);
    let design = id
        .design
        .clone()
        .unwrap_or(Design::Grid { axes: Vec::new() });
    let joints = rows.iter().map(|r| r.rms_error.len()).max().unwrap_or(0);
    let csv = dir.join(format!("{stem}.csv"));
    let tmp = dir.join(format!("{stem}.csv.tmp"));
    write_keyed_rows(&tmp, &design.keys(), joints, &rows)?;
    std::fs::rename(&tmp, &csv).map_err(|e| io(&csv, &e))?;
    id.shard = None;
    id.finished = rows.len();
    id.state = "complete".into();
    crate::report::write_json(&csv.with_extension("json"), &id)?;
    let stats = StudyStats::of(&rows);
    Ok(Merged {
        rows,
        design,
        id,
        parts,
        csv,
        stats,
    })
}
