//! `shutter-fmu sweep` end to end: the files it writes and what they say, against the physics and
//! against statistics worked out here from results.csv; the same results for any thread count; a
//! failing sample recorded; an interrupted sweep resumed to the same results; a study folder never
//! overwritten.

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn cmd() -> Command {
    Command::cargo_bin("shutter-fmu").unwrap()
}

fn temp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn write_spec(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn sweep(spec: &Path, out: &Path, extra: &[&str]) -> String {
    let output = cmd().args(["sweep", "--quiet", "--spec"]).arg(spec).arg("--out").arg(out).args(extra).output().unwrap();
    assert!(output.status.success(), "sweep failed: {}", String::from_utf8_lossy(&output.stderr));
    String::from_utf8(output.stdout).unwrap()
}

fn refused(spec: &Path, out: &Path, extra: &[&str]) -> String {
    let output = cmd().args(["sweep", "--quiet", "--spec"]).arg(spec).arg("--out").arg(out).args(extra).output().unwrap();
    assert!(!output.status.success(), "accepted: {}", String::from_utf8_lossy(&output.stdout));
    String::from_utf8(output.stderr).unwrap()
}

/// results.csv as (header, rows of fields).
fn results(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut reader = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let header = reader.headers().unwrap().iter().map(str::to_string).collect();
    let rows = reader.records().map(|r| r.unwrap().iter().map(str::to_string).collect()).collect();
    (header, rows)
}

fn column(header: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    let k = header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[k].parse().unwrap()).collect()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

const CHAIN_STUDY: &str = r#"
[sweep]
samples = 12
seed = 4
duration = 0.3
[parameters]
"blade.mass" = { distribution = "normal", mean = 1.0, std = 0.05 }
"bearing.preload" = { distribution = "uniform", low = 40.0, high = 60.0 }
[budgets]
jitter_rms_x = 2.85e-3
"#;

#[test]
fn the_thread_count_does_not_change_a_single_byte_of_the_results() {
    let tmp = temp();
    let spec = write_spec(tmp.path(), CHAIN_STUDY);
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    sweep(&spec, &one, &["--jobs", "1"]);
    sweep(&spec, &two, &["--jobs", "2"]);
    for file in ["samples.csv", "results.csv", "summary.json"] {
        assert_eq!(std::fs::read(one.join(file)).unwrap(), std::fs::read(two.join(file)).unwrap(), "{file}");
    }
    for picture in ["distribution_peak_force.png", "distribution_jitter_rms_x.png", "sensitivity.png"] {
        assert_eq!(&std::fs::read(one.join(picture)).unwrap()[..8], b"\x89PNG\r\n\x1a\n", "{picture}");
    }
}

#[test]
fn the_summary_states_what_the_results_say() {
    let tmp = temp();
    let spec = write_spec(tmp.path(), CHAIN_STUDY);
    let out = tmp.path().join("out");
    let stdout = sweep(&spec, &out, &[]);
    let (header, rows) = results(&out);
    assert_eq!(rows.len(), 12);
    let s = summary(&out);
    assert_eq!(s["samples"], 12);
    assert_eq!(s["finished"], 12);
    // Each figure's mean, sample standard deviation and median, worked out here.
    for (k, name) in
        ["peak_force_N", "peak_moment_N_m", "jitter_rms_x_arcsec", "jitter_rms_y_arcsec", "ree80_arcsec", "ellipticity"].iter().enumerate()
    {
        let mut x = column(&header, &rows, name);
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let std = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        x.sort_by(f64::total_cmp);
        let median = 0.5 * (x[5] + x[6]);
        let f = &s["figures"][k];
        assert_eq!(f["column"], *name);
        let close = |a: &serde_json::Value, b: f64| (a.as_f64().unwrap() - b).abs() <= 1e-12 * b.abs();
        assert!(close(&f["mean"], mean) && close(&f["std"], std), "{name}: {f}");
        assert!(close(&f["percentiles"][2]["value"], median), "{name}: {f}");
        assert!(std > 0.0, "{name} varies with the blade mass");
    }
    // The budgets: the pointing model's two, and the spec's jitter budget, with verdicts that agree.
    let budgets = s["budgets"].as_array().unwrap();
    let keys: Vec<&str> = budgets.iter().map(|b| b["figure"].as_str().unwrap()).collect();
    assert_eq!(keys, ["ree80", "ellipticity", "jitter_rms_x"]);
    let jitter = column(&header, &rows, "jitter_rms_x_arcsec");
    let verdicts = column(&header, &rows, "jitter_rms_x_ok");
    let above = jitter.iter().filter(|j| **j > 2.85e-3).count();
    assert!(above > 0 && above < 12, "the budget splits the samples: {jitter:?}");
    for (j, ok) in jitter.iter().zip(&verdicts) {
        assert_eq!(*ok == 1.0, *j <= 2.85e-3);
    }
    assert_eq!(budgets[2]["exceedances"], above);
    assert_eq!(budgets[2]["of"], 12);
    let interval = budgets[2]["interval95"].as_array().unwrap();
    let p = above as f64 / 12.0;
    assert!(interval[0].as_f64().unwrap() < p && p < interval[1].as_f64().unwrap());
    assert!(stdout.contains(&format!("jitter_rms_x > 0.00285 arcsec: {above} of 12")), "{stdout}");
    // The jitter follows the blade's imbalance: their rank correlation is strong and positive.
    let rho = s["sensitivity"]["figures"][2]["rho"][0].as_f64().unwrap();
    assert_eq!(s["sensitivity"]["parameters"][0], "blade.mass");
    assert!(rho > 0.8, "ρ(jitter x, blade.mass) = {rho}");
}

#[test]
fn constant_speed_peaks_are_the_rotating_imbalance_force_and_its_moment() {
    // Far below the rocking modes (~100 Hz) the plate reads the blade's centrifugal force m_p r ω²,
    // and about O its moment m_p r ω² d; the dynamic corrections are of order (ω/ω₁)² < 1e-5.
    let tmp = temp();
    let spec = write_spec(
        tmp.path(),
        "[sweep]\nsampling = \"grid\"\nrun = \"constant\"\n[parameters]\n\"blade.mass\" = { values = [0.5, 2.0] }\n\
         \"drive.speed\" = { values = [0.25, 2.0] }\n[fixed]\n\"bearing.cage_imbalance\" = 0.0\n",
    );
    let out = tmp.path().join("out");
    sweep(&spec, &out, &[]);
    let (header, rows) = results(&out);
    let (mass, speed) = (column(&header, &rows, "blade.mass"), column(&header, &rows, "drive.speed"));
    let (force, moment) = (column(&header, &rows, "peak_force_N"), column(&header, &rows, "peak_moment_N_m"));
    let defaults = shutter_model::Parameters::default();
    for i in 0..4 {
        let centrifugal = mass[i] * defaults.blade.radius * speed[i] * speed[i];
        assert!((force[i] / centrifugal - 1.0).abs() < 1e-4, "sample {i}: {} vs {centrifugal}", force[i]);
        assert!((moment[i] / (centrifugal * defaults.blade.axial_offset) - 1.0).abs() < 1e-4, "sample {i}");
    }
    assert!(!header.iter().any(|h| h.starts_with("jitter")), "a constant run has no pointing figures: {header:?}");
}

#[test]
fn a_sample_whose_solver_fails_is_recorded_and_the_sweep_goes_on() {
    // A 1000 kg blade at 50 rad/s tears the shaft out of its races (the solver reports it diverged).
    let tmp = temp();
    let spec = write_spec(
        tmp.path(),
        "[sweep]\nsampling = \"grid\"\nrun = \"stroke\"\nduration = 0.3\n[parameters]\n\"blade.mass\" = { values = [1.0, 1000.0, 2.0] }\n\
         [fixed]\n\"drive.speed\" = 50\n",
    );
    let out = tmp.path().join("out");
    let stdout = sweep(&spec, &out, &[]);
    assert!(stdout.contains("1 failed"), "{stdout}");
    let (header, rows) = results(&out);
    let status = header.iter().position(|h| h == "status").unwrap();
    let statuses: Vec<&str> = rows.iter().map(|r| r[status].as_str()).collect();
    assert_eq!(statuses, ["ok", "failed", "ok"]);
    assert!(rows[1][status + 1].contains("diverged"), "{:?}", rows[1]);
    let s = summary(&out);
    assert_eq!(s["finished"], 2);
    assert_eq!(s["failed"][0]["id"], 1);
    assert_eq!(s["figures"][0]["count"], 2);
}

#[test]
fn a_study_whose_every_sample_fails_still_ends_with_its_errors_listed() {
    let tmp = temp();
    let spec = write_spec(
        tmp.path(),
        "[sweep]\nsampling = \"grid\"\nrun = \"stroke\"\nduration = 0.3\n[parameters]\n\"blade.mass\" = { values = [1000.0, 2000.0] }\n\
         [fixed]\n\"drive.speed\" = 50\n",
    );
    let out = tmp.path().join("out");
    let stdout = sweep(&spec, &out, &[]);
    assert!(stdout.contains("2 failed"), "{stdout}");
    let s = summary(&out);
    assert_eq!(s["finished"], 0);
    assert_eq!(s["failed"].as_array().unwrap().len(), 2);
    assert!(!out.join("distribution_peak_force.png").exists(), "no distribution without a finished sample");
    assert!(out.join("sensitivity.png").exists());
}

const LONG_STUDY: &str = r#"
[sweep]
samples = 160
seed = 9
[parameters]
"blade.mass" = { distribution = "normal", mean = 1.0, std = 0.02 }
"bearing.cage_imbalance" = { distribution = "lognormal", median = 1e-7, sigma = 0.5 }
"#;

fn runs_lines(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("runs.csv")).map(|t| t.lines().count()).unwrap_or(0)
}

#[test]
fn an_interrupted_sweep_keeps_its_rows_and_resumes_to_the_same_results() {
    let tmp = temp();
    let spec = write_spec(tmp.path(), LONG_STUDY);
    let reference = tmp.path().join("reference");
    sweep(&spec, &reference, &["--jobs", "2"]);

    // Killed part way (one thread: about 12 ms a sample, 2 s in all).
    let out = tmp.path().join("out");
    let exe = assert_cmd::cargo::cargo_bin("shutter-fmu");
    let mut child = std::process::Command::new(exe)
        .args(["sweep", "--quiet", "--jobs", "1", "--spec"])
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while runs_lines(&out) < 30 && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = runs_lines(&out) - 1;
    assert!((29..160).contains(&kept), "killed after {kept} samples");
    assert!(!out.join("results.csv").exists(), "nothing of the end is written before the end");
    // A crash could also leave a torn last line: it is dropped, not read.
    let mut torn = std::fs::OpenOptions::new().append(true).open(out.join("runs.csv")).unwrap();
    std::io::Write::write_all(&mut torn, b"159,ok,11.2").unwrap();
    drop(torn);

    let stdout = sweep(&spec, &out, &["--resume"]);
    assert!(stdout.contains(&format!("({} run now", 160 - kept)), "only the rest is run: {stdout}");
    for file in ["results.csv", "summary.json"] {
        assert_eq!(std::fs::read(out.join(file)).unwrap(), std::fs::read(reference.join(file)).unwrap(), "{file}");
    }
    assert_eq!(runs_lines(&out), 161, "one line per sample, the torn one gone");
    // The journal reads back whole: finishing from it alone gives the same results again.
    std::fs::remove_file(out.join("results.csv")).unwrap();
    sweep(&spec, &out, &["--merge"]);
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), std::fs::read(reference.join("results.csv")).unwrap());
}

#[test]
fn rows_from_another_runner_merge_in_any_order_into_the_same_results() {
    let tmp = temp();
    let spec = write_spec(tmp.path(), CHAIN_STUDY);
    let native = tmp.path().join("native");
    sweep(&spec, &native, &[]);
    let other = tmp.path().join("other");
    let stdout = sweep(&spec, &other, &["--plan-only"]);
    assert!(stdout.contains("planned 12 samples"), "{stdout}");
    assert!(other.join("samples.csv").exists() && !other.join("runs.csv").exists() && !other.join("results.csv").exists());
    // Planning again into the same folder is a no-op (a resuming runner re-plans); another plan is refused.
    let again = sweep(&spec, &other, &["--plan-only"]);
    assert!(again.contains("planned 12 samples"), "{again}");
    std::fs::create_dir(tmp.path().join("changed")).unwrap();
    let changed = write_spec(&tmp.path().join("changed"), &CHAIN_STUDY.replace("samples = 12", "samples = 13"));
    assert!(refused(&changed, &other, &["--plan-only"]).contains("another study"));
    // Merging before every sample has a run names what is missing.
    let journal = std::fs::read_to_string(native.join("runs.csv")).unwrap();
    let mut lines: Vec<&str> = journal.lines().collect();
    let header = lines.remove(0);
    lines.reverse();
    std::fs::write(other.join("runs.csv"), format!("{header}\n{}\n", lines[..10].join("\n"))).unwrap();
    let message = refused(&spec, &other, &["--merge"]);
    assert!(message.contains("2 of 12 samples have no run"), "{message}");
    std::fs::write(other.join("runs.csv"), format!("{header}\n{}\n", lines.join("\n"))).unwrap();
    sweep(&spec, &other, &["--merge"]);
    for file in ["results.csv", "summary.json"] {
        assert_eq!(std::fs::read(other.join(file)).unwrap(), std::fs::read(native.join(file)).unwrap(), "{file}");
    }
}

#[test]
fn a_folder_holding_a_study_is_never_overwritten_or_mixed_with_another() {
    let tmp = temp();
    let spec = write_spec(tmp.path(), CHAIN_STUDY);
    let out = tmp.path().join("out");
    sweep(&spec, &out, &[]);
    let before = std::fs::read(out.join("results.csv")).unwrap();
    let message = refused(&spec, &out, &[]);
    assert!(message.contains("already holds a study") && message.contains("--resume"), "{message}");
    let changed_dir = tmp.path().join("changed");
    std::fs::create_dir(&changed_dir).unwrap();
    let changed = write_spec(&changed_dir, &CHAIN_STUDY.replace("seed = 4", "seed = 5"));
    let message = refused(&changed, &out, &["--resume"]);
    assert!(message.contains("another study"), "{message}");
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), before);
    let message = refused(&spec, &tmp.path().join("empty"), &["--resume"]);
    assert!(message.contains("holds no study"), "{message}");
    let message = refused(&spec, &tmp.path().join("x"), &["--jobs", "0"]);
    assert!(message.contains("--jobs = 0"), "{message}");
}
