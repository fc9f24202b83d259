//! `trace.arrow` (Arrow IPC file) read back with the `arrow-ipc` reader: the columns of
//! `trace.csv`, each value bit for bit in its own precision and type, across record
//! batches; the streamed file equal to the in-memory one; the CLI's `--arrow`.

use std::path::Path;
use std::process::Command;

use arrow_array::{Array, Float32Array, Float64Array};
use arrow_ipc::reader::FileReader;
use arrow_schema::DataType;
use tsmc_hil::report::arrow::{write_trace_arrow, ArrowFile, BATCH_ROWS};
use tsmc_hil::run::{Row, TraceSink};
use tsmc_hil::scenario::Scenario;
use tsmc_hil::{simulate, LinkKind, Precision};

/// The file's columns as `f64` (an `f32` column widened, exactly), with its schema's
/// types and metadata, and the number of record batches.
struct Read {
    names: Vec<String>,
    types: Vec<DataType>,
    columns: Vec<Vec<f64>>,
    batches: usize,
    metadata: std::collections::HashMap<String, String>,
}

fn read(path: &Path) -> Read {
    let reader = FileReader::try_new(std::fs::File::open(path).unwrap(), None).unwrap();
    let schema = reader.schema();
    let mut out = Read {
        names: schema.fields().iter().map(|f| f.name().clone()).collect(),
        types: schema
            .fields()
            .iter()
            .map(|f| f.data_type().clone())
            .collect(),
        columns: vec![Vec::new(); schema.fields().len()],
        batches: 0,
        metadata: schema.metadata().clone(),
    };
    for batch in reader {
        let batch = batch.unwrap();
        out.batches += 1;
        for (c, col) in out.columns.iter_mut().zip(batch.columns()) {
            assert_eq!(col.null_count(), 0);
            if let Some(a) = col.as_any().downcast_ref::<Float64Array>() {
                c.extend(a.values().iter().copied());
            } else if let Some(a) = col.as_any().downcast_ref::<Float32Array>() {
                c.extend(a.values().iter().map(|&x| f64::from(x)));
            } else {
                panic!("unexpected column type {:?}", col.data_type());
            }
        }
    }
    out
}

/// Every value of a run, in both precisions, over more rows than one batch holds:
/// the plant's columns `Float64`, the f32 controller's `Float32` (their values, widened,
/// are what the run holds, so equality of the bits is the test), the names those of
/// `trace.csv`'s header, the metadata the run's.
#[test]
fn trace_arrow_reads_back_bit_for_bit_in_its_own_types() {
    for precision in [Precision::F32, Precision::F64] {
        let mut scenario = Scenario::section4();
        // more rows than one record batch: 70,000 periods of 1 ms
        scenario.duration = (BATCH_ROWS as f64 + 4464.0) * scenario.period;
        scenario.precision = precision;
        let run = simulate(&scenario, LinkKind::Ideal).unwrap();
        assert!(run.rows.len() > BATCH_ROWS);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.arrow");
        write_trace_arrow(&path, &run.rows, precision).unwrap();
        let r = read(&path);
        assert_eq!(r.batches, 2);
        assert_eq!(r.names, Row::header(2, 7));
        let narrow_from = r.names.iter().position(|h| h == "tau1").unwrap();
        for (i, ty) in r.types.iter().enumerate() {
            let want = if precision == Precision::F32 && i >= narrow_from {
                DataType::Float32
            } else {
                DataType::Float64
            };
            assert_eq!(ty, &want, "column {}", r.names[i]);
        }
        let name = match precision {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        };
        assert_eq!(r.metadata["precision"], name);
        assert_eq!(r.metadata["joints"], "2");
        assert_eq!(r.metadata["parameters"], "7");
        for (k, row) in run.rows.iter().enumerate() {
            for (i, &x) in row.values().iter().enumerate() {
                let got = r.columns[i][k];
                assert!(
                    got.to_bits() == x.to_bits() || (got.is_nan() && x.is_nan()),
                    "row {k}, {} = {got} (run: {x})",
                    r.names[i]
                );
            }
        }
        for c in &r.columns {
            assert_eq!(c.len(), run.rows.len());
        }
    }
}

/// Rows fed one at a time as a run streams them (`--stream-trace --arrow`) make the
/// same file, byte for byte, as the rows written at the end; no rows, an empty file
/// (no schema without a first row, as for `trace.csv`).
#[test]
fn streamed_arrow_is_the_same_file_and_empty_is_empty() {
    let mut scenario = Scenario::section4();
    scenario.duration = 2.0;
    let run = simulate(&scenario, LinkKind::Ideal).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.arrow"), dir.path().join("b.arrow"));
    write_trace_arrow(&a, &run.rows, Precision::F32).unwrap();
    let sink = ArrowFile::create(&b, Precision::F32).unwrap();
    for row in &run.rows {
        sink.row(row).unwrap();
    }
    sink.finish().unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let empty = dir.path().join("empty.arrow");
    write_trace_arrow(&empty, &[], Precision::F64).unwrap();
    assert_eq!(std::fs::metadata(&empty).unwrap().len(), 0);
}

/// The CLI: `--arrow` writes trace.arrow beside trace.csv with the same rows, in memory
/// and streamed (the same bytes); without it, a trace.arrow of an earlier run does not
/// stay behind; where no trace is written the flag is warned about.
#[test]
fn cli_arrow_flag() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str], out: &Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
            .args(args)
            .args(["--quiet", "--no-plots", "--duration", "2", "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o
    };
    let (mem, stream) = (dir.path().join("mem"), dir.path().join("stream"));
    run(&["--arrow"], &mem);
    run(&["--arrow", "--stream-trace"], &stream);
    let bytes = std::fs::read(mem.join("trace.arrow")).unwrap();
    assert_eq!(bytes, std::fs::read(stream.join("trace.arrow")).unwrap());
    let r = read(&mem.join("trace.arrow"));
    let csv_rows = std::fs::read_to_string(mem.join("trace.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(r.columns[0].len(), csv_rows);
    // a later run without --arrow: the old trace.arrow goes (the folder holds one run)
    run(&[], &mem);
    assert!(!mem.join("trace.arrow").exists());
    // a command that writes no trace warns that the flag does nothing
    let o = Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
        .args([
            "sweep",
            "--vary",
            "sensor.seed=1,2",
            "--duration",
            "0.1",
            "--arrow",
        ])
        .args(["--quiet", "--no-plots", "--out"])
        .arg(dir.path().join("sweep"))
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--arrow has no effect"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
