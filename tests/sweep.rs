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
check_samples = 2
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
    // No grid axes: one cell, the whole study, and nothing pooled.
    assert_eq!(s["grid"].as_array().unwrap().len(), 0);
    assert_eq!(s["cells"].as_array().unwrap().len(), 1);
    assert!(s.get("pooled").is_none());
    let cell = &s["cells"][0];
    assert_eq!((cell["samples"].as_u64(), cell["finished"].as_u64()), (Some(12), Some(12)));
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
        let f = &cell["figures"][k];
        assert_eq!(f["column"], *name);
        let close = |a: &serde_json::Value, b: f64| (a.as_f64().unwrap() - b).abs() <= 1e-12 * b.abs();
        assert!(close(&f["mean"], mean) && close(&f["std"], std), "{name}: {f}");
        assert!(close(&f["percentiles"][2]["value"], median), "{name}: {f}");
        assert!(std > 0.0, "{name} varies with the blade mass");
    }
    // The budgets: the pointing model's two, and the spec's jitter budget, with verdicts that agree.
    let budgets = cell["budgets"].as_array().unwrap();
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
    let rho = cell["sensitivity"]["figures"][2]["rho"][0].as_f64().unwrap();
    assert_eq!(cell["sensitivity"]["parameters"][0], "blade.mass");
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
    // A pure grid: one sample per cell, its values (no statistics), and a note that says so.
    let cells = s["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 3);
    assert_eq!(cells[1]["grid"]["blade.mass"], 1000.0);
    assert_eq!(cells[1]["status"], "failed");
    assert!(cells[1]["error"].as_str().unwrap().contains("diverged"));
    let force = column(&header, &rows[..1], "peak_force_N")[0];
    assert_eq!((cells[0]["status"].as_str(), cells[0]["values"]["peak_force"].as_f64()), (Some("ok"), Some(force)));
    assert!(cells[0].get("figures").is_none());
    assert!(s["note"].as_str().unwrap().contains("statistics need draws"), "{}", s["note"]);
    assert!(!out.join("distribution_peak_force.png").exists(), "a pure grid has no distribution per cell");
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
}

const LONG_STUDY: &str = r#"
[sweep]
samples = 160
seed = 9
check_samples = 1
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

/// A PNG's height in pixels (its IHDR chunk).
fn png_height(path: &Path) -> u32 {
    let bytes = std::fs::read(path).unwrap();
    u32::from_be_bytes(bytes[20..24].try_into().unwrap())
}

fn chain_figures(p: &shutter_model::Parameters, stop: f64, step: f64) -> [f64; 6] {
    let f = shutter_model::pointing::chain::figures(p, &shutter_model::pointing::PointingParameters::default(), stop, step).unwrap();
    [f.peak_force_n, f.peak_moment_n_m, f.rms_arcsec[0], f.rms_arcsec[1], f.ree80_arcsec, f.ellipticity]
}

const FIGURE_COLUMNS: [&str; 6] =
    ["peak_force_N", "peak_moment_N_m", "jitter_rms_x_arcsec", "jitter_rms_y_arcsec", "ree80_arcsec", "ellipticity"];

#[test]
fn a_grid_with_draws_is_summarised_cell_by_cell_and_pooled_only_where_asked() {
    // The jitter grows about as the speed squared: a budget between the two speeds' nominal jitter
    // (worked out here from the chain itself) leaves one cell far below it and the other far above.
    let nominal = |speed: f64| {
        let mut p = shutter_model::Parameters::default();
        p.drive.speed = speed;
        chain_figures(&p, 0.3, 2.5e-4)[2]
    };
    let (slow, fast) = (nominal(0.5), nominal(1.0));
    assert!(fast > 2.0 * slow, "{slow} {fast}");
    let budget = (slow * fast).sqrt();
    let text = format!(
        "[sweep]\nsamples = 16\nseed = 2\nduration = 0.3\ncheck_samples = 0\n[parameters]\n\"drive.speed\" = {{ values = [0.5, 1.0] }}\n\
         \"blade.mass\" = {{ distribution = \"normal\", mean = 1.0, std = 0.05 }}\n\
         \"bearing.preload\" = {{ distribution = \"uniform\", low = 40.0, high = 60.0 }}\n[budgets]\njitter_rms_x = {budget:e}\n"
    );
    let tmp = temp();
    let spec = write_spec(tmp.path(), &text);
    let out = tmp.path().join("out");
    let stdout = sweep(&spec, &out, &[]);
    let (header, rows) = results(&out);
    let s = summary(&out);
    assert_eq!(s["grid"], serde_json::json!(["drive.speed"]));
    assert!(s.get("pooled").is_none(), "nothing pooled unless the spec asks");
    let cells = s["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 2);
    let speed = column(&header, &rows, "drive.speed");
    let jitter = column(&header, &rows, "jitter_rms_x_arcsec");
    let mass = column(&header, &rows, "blade.mass");
    let mut exceedances = Vec::new();
    for (cell, value) in cells.iter().zip([0.5, 1.0]) {
        assert_eq!(cell["grid"]["drive.speed"], value);
        // The cell's rows, picked from results.csv by their grid value.
        let ids: Vec<usize> = (0..rows.len()).filter(|&i| speed[i] == value).collect();
        assert_eq!(ids.len(), 16);
        let x: Vec<f64> = ids.iter().map(|&i| jitter[i]).collect();
        let k = x.iter().filter(|j| **j > budget).count();
        exceedances.push(k);
        let b = &cell["budgets"][2];
        assert_eq!((b["figure"].as_str(), b["exceedances"].as_u64(), b["of"].as_u64()), (Some("jitter_rms_x"), Some(k as u64), Some(16)));
        let interval = shutter_fmu::study::clopper_pearson(k, 16, 0.95).unwrap();
        assert_eq!(b["interval95"], serde_json::json!(interval));
        let mean = x.iter().sum::<f64>() / 16.0;
        assert!((cell["figures"][2]["mean"].as_f64().unwrap() / mean - 1.0).abs() < 1e-12);
        // Spearman within the cell, over the drawn parameters only: the grid axis is not one of them.
        assert_eq!(cell["sensitivity"]["parameters"], serde_json::json!(["blade.mass", "bearing.preload"]));
        let m: Vec<f64> = ids.iter().map(|&i| mass[i]).collect();
        let rho = shutter_fmu::study::spearman(&m, &x).unwrap();
        assert!((cell["sensitivity"]["figures"][2]["rho"][0].as_f64().unwrap() - rho).abs() < 1e-12);
        assert!(stdout.contains(&format!("cell drive.speed = {value}: 16 samples")), "{stdout}");
        assert!(stdout.contains(&format!("jitter_rms_x > {budget} arcsec: {k} of 16")), "{stdout}");
    }
    assert_eq!(exceedances, [0, 16], "the cells differ as the physics says");
    assert!(!stdout.contains("POOLED"), "{stdout}");
    // One row of panels per cell.
    assert!(png_height(&out.join("distribution_jitter_rms_x.png")) > 2 * 600);

    // Pooled figures where the spec asks for them, labelled as such, with the grid axis among ρ's.
    let pooled_dir = tmp.path().join("pooled");
    std::fs::create_dir(&pooled_dir).unwrap();
    let spec = write_spec(&pooled_dir, &text.replace("check_samples = 0", "check_samples = 0\npooled = true"));
    let out = pooled_dir.join("out");
    let stdout = sweep(&spec, &out, &[]);
    let s = summary(&out);
    let pooled = &s["pooled"];
    assert!(pooled["label"].as_str().unwrap().contains("pooled over all 2 grid cells"), "{pooled}");
    assert_eq!((pooled["budgets"][2]["exceedances"].as_u64(), pooled["budgets"][2]["of"].as_u64()), (Some(16), Some(32)));
    assert_eq!(pooled["sensitivity"]["parameters"], serde_json::json!(["drive.speed", "blade.mass", "bearing.preload"]));
    assert_eq!(s["cells"][1]["budgets"][2]["exceedances"], 16);
    assert!(stdout.contains("POOLED") && stdout.contains("16 of 32"), "{stdout}");
}

#[test]
fn short_ramps_and_light_preloads_stay_within_the_tolerance_and_the_check_measures_the_rest() {
    // The edges of the parameter space: a 3 ms ramp, preloads down to 30 N. Each sample's figures
    // against the 10 µs chain run here, directly.
    let text = "[sweep]\nsamples = 4\nseed = 8\nduration = 0.3\ncheck_samples = 2\n[parameters]\n\
                \"drive.accel_time\" = { values = [0.003, 0.01] }\n\
                \"bearing.preload\" = { distribution = \"uniform\", low = 30.0, high = 60.0 }\n";
    let tmp = temp();
    let spec = write_spec(tmp.path(), text);
    let out = tmp.path().join("out");
    let stdout = sweep(&spec, &out, &[]);
    let (header, rows) = results(&out);
    let (accel, preload) = (column(&header, &rows, "drive.accel_time"), column(&header, &rows, "bearing.preload"));
    let values: Vec<Vec<f64>> = FIGURE_COLUMNS.iter().map(|c| column(&header, &rows, c)).collect();
    let tolerance = 1e-3;
    let parameters = |i: usize| {
        let mut p = shutter_model::Parameters::default();
        p.drive.accel_time = accel[i];
        p.bearing.preload = preload[i];
        p
    };
    let mut references = Vec::new();
    for i in 0..rows.len() {
        let reference = chain_figures(&parameters(i), 0.3, 1e-5);
        for k in [2, 3, 4] {
            let deviation = (values[k][i] / reference[k] - 1.0).abs();
            assert!(
                deviation <= tolerance,
                "sample {i} (ramp {} s, preload {} N): {} off by {deviation:.2e}",
                accel[i],
                preload[i],
                FIGURE_COLUMNS[k]
            );
        }
        references.push(reference);
    }
    // The edge is real: the study's default step alone is off by more than the tolerance there.
    let short = (0..rows.len()).find(|&i| accel[i] == 0.003).unwrap();
    let coarse = chain_figures(&parameters(short), 0.3, 2.5e-4);
    let off = (coarse[2] / references[short][2] - 1.0).abs();
    assert!(off > tolerance, "a 3 ms ramp at 0.25 ms is off by {off:.2e}");

    // The check: the samples that ran coarser than the reference step, re-run at it; the largest
    // deviation it reports is the one worked out here from the direct runs.
    let s = summary(&out);
    let e = &s["numerical_error"];
    let steps = column(&header, &rows, "coupling_step_s");
    let at_coarse: Vec<usize> = (0..rows.len()).filter(|&i| steps[i] > 1e-5 * (1.0 + 1e-9)).collect();
    assert!(!at_coarse.is_empty() && at_coarse.len() < rows.len(), "{steps:?}");
    assert_eq!(e["at_reference_step"].as_u64().unwrap() as usize, rows.len() - at_coarse.len());
    let checked: Vec<usize> = e["samples"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as usize).collect();
    assert!(!checked.is_empty() && checked.iter().all(|id| at_coarse.contains(id)), "{checked:?} of {at_coarse:?}");
    for (k, figure) in e["figures"].as_array().unwrap().iter().enumerate() {
        let (largest, sample) = checked
            .iter()
            .map(|&i| ((values[k][i] - references[i][k]).abs() / references[i][k].abs(), i))
            .fold((-1.0, 0), |a, b| if b.0 > a.0 { b } else { a });
        assert_eq!(figure["largest_relative"].as_f64().unwrap(), largest, "{figure}");
        assert_eq!(figure["sample"].as_u64().unwrap() as usize, sample);
        assert_eq!(figure["held"].as_bool().unwrap(), [2, 3, 4].contains(&k));
    }
    assert_eq!(e["exceeded"], false);
    assert!(stdout.contains("numerical error:") && stdout.contains("jitter_rms_x"), "{stdout}");
    let check = std::fs::read_to_string(out.join("check.csv")).unwrap();
    assert_eq!(check.lines().count(), 1 + checked.len());
}

#[test]
fn a_study_off_by_more_than_its_tolerance_warns_or_fails_as_its_spec_says() {
    let text = "[sweep]\nsamples = 2\nseed = 1\nduration = 0.3\ncheck_samples = 1\ntolerance = 1e-12\n[parameters]\n\
                \"blade.mass\" = { distribution = \"normal\", mean = 1.0, std = 0.02 }\n";
    let tmp = temp();
    let spec = write_spec(tmp.path(), text);
    let out = tmp.path().join("warn");
    let output = cmd().args(["sweep", "--quiet", "--spec"]).arg(&spec).arg("--out").arg(&out).output().unwrap();
    assert!(output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("WARNING") && stderr.contains("exceeds its tolerance 1e-12") && stderr.contains("\"warn\""), "{stderr}");
    assert_eq!(summary(&out)["numerical_error"]["exceeded"], true);
    let failing = tmp.path().join("fail");
    std::fs::create_dir(&failing).unwrap();
    let spec = write_spec(&failing, &text.replace("tolerance = 1e-12", "tolerance = 1e-12\non_exceeded = \"fail\""));
    let stderr = refused(&spec, &failing.join("out"), &[]);
    assert!(stderr.contains("exceeds its tolerance") && stderr.contains("on_exceeded = \"fail\""), "{stderr}");
    let s = summary(&failing.join("out"));
    assert_eq!((s["numerical_error"]["exceeded"].as_bool(), s["numerical_error"]["on_exceeded"].as_str()), (Some(true), Some("fail")));
}
