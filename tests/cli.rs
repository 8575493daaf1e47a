//! End-to-end tests of the `shutter-fmu` command line (src/cli/): outputs checked against docs/model.md and
//! the inputs the tests give, failures checked for one clear line and no half-done output.

use assert_cmd::Command;
use shutter_model::analysis::waterfall::{order_lines, tracking_period_hz};
use shutter_model::rotor::parameters::{Parameters, PARAMETER_TABLE};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

fn cmd() -> Command {
    Command::cargo_bin("shutter-fmu").unwrap()
}

/// A CSV with a header row, read into (headers, columns).
struct Table {
    headers: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Table {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        let headers: Vec<String> = lines.next().expect("header").split(',').map(str::to_string).collect();
        let mut columns = vec![Vec::new(); headers.len()];
        for (i, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), headers.len(), "row {} of {}", i + 2, path.display());
            for (k, c) in cells.iter().enumerate() {
                columns[k].push(c.parse().unwrap_or_else(|_| panic!("row {}: '{c}' is not a number", i + 2)));
            }
        }
        Table { headers, columns }
    }

    fn column(&self, name: &str) -> &[f64] {
        let k = self.headers.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
        &self.columns[k]
    }

    fn rows(&self) -> usize {
        self.columns[0].len()
    }
}

/// Runs `simulate` with `args` and `--out <dir>/F.csv`; returns the table.
fn simulate(dir: &Path, args: &[&str]) -> Table {
    let out = dir.join("F.csv");
    cmd().arg("simulate").args(args).arg("--out").arg(&out).assert().success();
    Table::read(&out)
}

// ---------------------------------------------------------------------------------------------------
// simulate
// ---------------------------------------------------------------------------------------------------

#[test]
fn simulate_constant_speed_writes_the_documented_csv() {
    let dir = tempfile::tempdir().unwrap();
    let (duration, dt, speed): (f64, f64, f64) = (0.05, 1e-3, 0.75);
    let out = dir.path().join("F.csv");
    let output = cmd()
        .args(["simulate", "--profile", "constant", "--speed", "0.75", "--duration", "0.05", "--dt", "1e-3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert!(output.stderr.is_empty(), "a good run prints nothing on stderr");

    let text = std::fs::read_to_string(&out).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with("time,Fx,Fy,Fz,Mx,My,Mz,"), "{header}");
    let t = Table::read(&out);
    let expected_columns = [
        "time",
        "Fx",
        "Fy",
        "Fz",
        "Mx",
        "My",
        "Mz",
        "shaft.x",
        "shaft.y",
        "shaft.z",
        "shaft.theta_y",
        "shaft.theta_z",
        "shaft.angle",
        "shaft.speed",
        "bearing.min_deflection",
        "bearing.max_ball_load",
    ];
    assert_eq!(t.headers, expected_columns);

    // Samples at k·dt for k = 0 … duration/dt: both ends are included, so duration/dt + 1 rows.
    // (Floating point may make duration/dt land just below an integer; ±1 row is tolerated.)
    let n = (duration / dt).round() as usize + 1;
    assert!(t.rows().abs_diff(n) <= 1, "{} rows, expected {n} ± 1", t.rows());
    let time = t.column("time");
    assert_eq!(time[0], 0.0);
    assert!((time[time.len() - 1] - duration).abs() <= dt, "last sample {}", time[time.len() - 1]);
    for (k, &ti) in time.iter().enumerate() {
        assert!((ti - k as f64 * dt).abs() <= 1e-12, "sample {k} at {ti}, not {}", k as f64 * dt);
    }

    for (&ti, (&w, &a)) in time.iter().zip(t.column("shaft.speed").iter().zip(t.column("shaft.angle"))) {
        assert_eq!(w, speed, "shaft.speed at {ti}");
        assert!((a - speed * ti).abs() <= 1e-9, "shaft.angle {a} at {ti}, expected {}", speed * ti);
    }
    // At constant speed the drive exerts no reaction torque: M_x = −I_p ω̇ = 0.
    assert!(t.column("Mx").iter().all(|m| *m == 0.0));
    // The preload state (docs/model.md §10): every ball is deflected about 2 µm, carries about 19.3 N.
    let d = t.column("bearing.min_deflection");
    assert!((d[0] - 2.01e-6).abs() < 0.01e-6, "{}", d[0]);
    let q = t.column("bearing.max_ball_load");
    let q0 = 50.0 / (10.0 * (15f64.to_radians()).sin());
    assert!((q[0] - q0).abs() < 1e-6 * q0, "{} vs Q0 = {q0}", q[0]);
    // Nothing but the CSV is left in the folder (no temporary files).
    assert_eq!(entries(dir.path()), vec!["F.csv".to_string()]);
}

/// docs/model.md §5: at rest until t₀, ramp to ω_set in t_acc, hold t_hold, ramp to 0 in t_dec.
fn trapezoid(t: f64, w: f64, t0: f64, acc: f64, hold: f64, dec: f64) -> f64 {
    let t1 = t0 + acc;
    let t2 = t1 + hold;
    let t3 = t2 + dec;
    if t <= t0 {
        0.0
    } else if t < t1 {
        w * (t - t0) / acc
    } else if t <= t2 {
        w
    } else if t < t3 {
        w * (t3 - t) / dec
    } else {
        0.0
    }
}

#[test]
fn simulate_default_profile_is_the_trapezoid_of_the_drive_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let t = simulate(dir.path(), &["--duration", "0.3", "--dt", "1e-3"]);
    let (time, speed) = (t.column("time"), t.column("shaft.speed"));
    // drive.* defaults of docs/model.md §10: ω_set 0.75, t₀ 0.1, t_acc 0.01, hold 2.0, t_dec 0.01.
    for (&ti, &w) in time.iter().zip(speed) {
        let expected = trapezoid(ti, 0.75, 0.1, 0.01, 2.0, 0.01);
        assert!((w - expected).abs() <= 1e-9, "shaft.speed {w} at {ti}, expected {expected}");
    }
    let at = |target: f64| {
        let k = time.iter().position(|x| (x - target).abs() < 1e-9).unwrap();
        speed[k]
    };
    assert_eq!(at(0.05), 0.0, "at rest before drive.start_time");
    assert!((at(0.105) - 0.375).abs() < 1e-9, "half way up the ramp");
    assert!((at(0.2) - 0.75).abs() < 1e-12, "hold at drive.speed");
    // M_x = −I_p ω̇: −0.0183 · 75 rad/s² on the ramp, 0 during the hold (docs/model.md §7).
    let mx = t.column("Mx");
    let k = time.iter().position(|x| (x - 0.105).abs() < 1e-9).unwrap();
    assert!((mx[k] + 0.0183 * 75.0).abs() < 1e-9, "{}", mx[k]);
    let k = time.iter().position(|x| (x - 0.2).abs() < 1e-9).unwrap();
    assert_eq!(mx[k], 0.0);
}

/// `simulate --step-means`: the CSV gains Fx_mean … Mz_mean, each load averaged over the interval
/// ending at the row. Mx = −I_p ω̇ (docs/model.md §7) gives their reference: −I_p times the speed
/// gained over the interval, divided by it. On a 3 ms grid the ramp (0.1 to 0.11 s) starts and
/// ends inside an interval, which takes 2 ms of it.
#[test]
fn simulate_step_means_average_each_interval_across_the_drive_corners() {
    let dir = tempfile::tempdir().unwrap();
    let dt = 3e-3;
    let t = simulate(dir.path(), &["--duration", "0.3", "--dt", "3e-3", "--step-means"]);
    let means: Vec<String> = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].iter().map(|c| format!("{c}_mean")).collect();
    assert_eq!(&t.headers[t.headers.len() - 6..], &means[..], "the six means come last");
    for (load, mean) in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].iter().zip(&means) {
        assert_eq!(t.column(mean)[0], t.column(load)[0], "before the first interval, {mean} is {load}");
    }
    let inertia_polar = Parameters::default().rotor().inertia_polar;
    let (time, mx) = (t.column("time"), t.column("Mx_mean"));
    for k in 1..t.rows() {
        let gained = trapezoid(time[k], 0.75, 0.1, 0.01, 2.0, 0.01) - trapezoid(time[k - 1], 0.75, 0.1, 0.01, 2.0, 0.01);
        let expected = -inertia_polar * gained / dt;
        assert!((mx[k] - expected).abs() <= 1e-9, "Mx_mean {} at {} s, expected {expected}", mx[k], time[k]);
    }
    let straddling = time.iter().position(|x| (x - 0.102).abs() < 1e-9).unwrap();
    assert!((mx[straddling] + inertia_polar * 75.0 * 2.0 / 3.0).abs() < 1e-9, "two thirds of the ramp: {}", mx[straddling]);
    // Without the flag the CSV has the channels only.
    let plain = simulate(dir.path(), &["--duration", "0.01", "--dt", "1e-3"]);
    assert!(!plain.headers.iter().any(|h| h.ends_with("_mean")), "{:?}", plain.headers);
}

#[test]
fn simulate_trapezoid_follows_set_drive_parameters_including_the_ramp_down() {
    let dir = tempfile::tempdir().unwrap();
    let t = simulate(
        dir.path(),
        &[
            "--profile",
            "trapezoid",
            "--speed",
            "-1.2",
            "--set",
            "drive.start_time=0.02",
            "--set",
            "drive.accel_time=0.04",
            "--set",
            "drive.hold_time=0.05",
            "--set",
            "drive.decel_time=0.02",
            "--duration",
            "0.15",
            "--dt",
            "1e-3",
        ],
    );
    let (time, speed) = (t.column("time"), t.column("shaft.speed"));
    for (&ti, &w) in time.iter().zip(speed) {
        let expected = trapezoid(ti, -1.2, 0.02, 0.04, 0.05, 0.02);
        assert!((w - expected).abs() <= 1e-9, "shaft.speed {w} at {ti}, expected {expected}");
    }
    // The angle is the integral of the speed: the trapezoid's area, −1.2·(0.02 + 0.05 + 0.01).
    let angle = t.column("shaft.angle");
    assert!((angle[angle.len() - 1] - (-1.2 * (0.02 + 0.05 + 0.01))).abs() < 1e-9, "{}", angle[angle.len() - 1]);
}

#[test]
fn simulate_table_profile_interpolates_linearly() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("speed.csv");
    let points = [(0.0, 0.0), (0.02, 0.5), (0.05, 0.2), (0.08, 1.0)];
    let mut text = String::from("time,speed\n");
    for (t, w) in points {
        text += &format!("{t},{w}\n");
    }
    std::fs::write(&table, text).unwrap();
    let profile = format!("table:{}", table.display());
    let t = simulate(dir.path(), &["--profile", &profile, "--duration", "0.08", "--dt", "1e-3"]);
    let interpolate = |x: f64| {
        let i = points.windows(2).position(|p| x <= p[1].0).unwrap_or(points.len() - 2);
        let ((t0, w0), (t1, w1)) = (points[i], points[i + 1]);
        w0 + (w1 - w0) * (x - t0) / (t1 - t0)
    };
    let (time, speed) = (t.column("time"), t.column("shaft.speed"));
    assert!(t.rows() >= 80);
    for (&ti, &w) in time.iter().zip(speed) {
        let expected = interpolate(ti);
        assert!((w - expected).abs() <= 1e-9, "shaft.speed {w} at {ti}, expected {expected}");
    }
}

#[test]
fn simulate_accepts_a_config_file_and_writes_an_svg_plot() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("p.toml");
    std::fs::write(&config, "[drive]\nspeed = 0.4\n").unwrap();
    let out = dir.path().join("F.csv");
    let plot = dir.path().join("F.svg");
    cmd()
        .args(["simulate", "--profile", "constant", "--duration", "0.01", "--dt", "1e-3", "--config"])
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .arg("--plot")
        .arg(&plot)
        .assert()
        .success();
    let t = Table::read(&out);
    assert!(t.column("shaft.speed").iter().all(|w| *w == 0.4));
    assert!(std::fs::read_to_string(&plot).unwrap().contains("<svg"));
}

// ---------------------------------------------------------------------------------------------------
// Failures: one line, non-zero exit, nothing written, nothing clobbered
// ---------------------------------------------------------------------------------------------------

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
    names.sort();
    names
}

/// Runs `args` (with `{OUT}` replaced by the target path) twice: without a target file, and with one
/// holding known content. Both times the command must fail with exactly one stderr line containing every
/// `fragment`, must not create the target or any other file, and must leave the existing one as it was.
fn fails_cleanly(dir: &Path, target: &str, args: &[&str], fragments: &[&str]) {
    let out = dir.join(target);
    let before = entries(dir);
    let expand = |args: &[&str]| -> Vec<String> {
        args.iter().map(|a| a.replace("{OUT}", &out.display().to_string()).replace("{DIR}", &dir.display().to_string())).collect()
    };
    let run = || {
        let output = cmd().args(expand(args)).output().unwrap();
        assert!(!output.status.success(), "{args:?} must fail");
        let stderr = String::from_utf8_lossy(&output.stderr).to_string();
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{args:?}: exactly one line on stderr, got {stderr:?}");
        for f in fragments {
            assert!(lines[0].contains(f), "{args:?}: '{}' should mention '{f}'", lines[0]);
        }
        assert!(output.stdout.is_empty(), "{args:?}: a failed run reports nothing on stdout");
    };

    assert!(!out.exists());
    run();
    assert!(!out.exists(), "{args:?} created {}", out.display());
    assert_eq!(entries(dir), before, "{args:?} left files behind");

    let known = "known content, not to be clobbered\n";
    std::fs::write(&out, known).unwrap();
    run();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), known, "{args:?} clobbered {}", out.display());
    std::fs::remove_file(&out).unwrap();
    assert_eq!(entries(dir), before, "{args:?} left files behind");
}

const QUICK: [&str; 4] = ["--duration", "0.01", "--dt", "1e-3"];

fn simulate_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["simulate", "--profile", "constant"];
    v.extend_from_slice(&QUICK);
    v.extend_from_slice(extra);
    v.extend_from_slice(&["--out", "{OUT}"]);
    v
}

#[test]
fn simulate_rejects_unknown_and_out_of_range_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fails_cleanly(d, "F.csv", &simulate_args(&["--set", "bearing.nonsense=1"]), &["bearing.nonsense"]);
    fails_cleanly(d, "F.csv", &simulate_args(&["--set", "bearing.balls=2"]), &["bearing.balls", "2", "3"]);
    fails_cleanly(d, "F.csv", &simulate_args(&["--set", "bearing.preload=abc"]), &["bearing.preload", "abc"]);
    fails_cleanly(d, "F.csv", &simulate_args(&["--set", "nonsense"]), &["nonsense"]);
    fails_cleanly(d, "F.csv", &simulate_args(&["--set", "bearing.ball_diameter=0.02"]), &["bearing.ball_diameter"]);
    fails_cleanly(d, "F.csv", &simulate_args(&["--speed", "100"]), &["drive.speed", "100"]);
}

#[test]
fn simulate_rejects_bad_config_files() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = tempfile::tempdir().unwrap();
    let bad = inputs.path().join("bad.toml");
    std::fs::write(&bad, "[bearing\npreload = = 80\n").unwrap();
    let bad = bad.display().to_string();
    fails_cleanly(dir.path(), "F.csv", &simulate_args(&["--config", &bad]), &[&bad]);

    let unknown = inputs.path().join("unknown.toml");
    std::fs::write(&unknown, "[bearing]\npreloadd = 80\n").unwrap();
    let unknown = unknown.display().to_string();
    fails_cleanly(dir.path(), "F.csv", &simulate_args(&["--config", &unknown]), &[&unknown, "preloadd"]);

    let missing = inputs.path().join("missing.toml").display().to_string();
    fails_cleanly(dir.path(), "F.csv", &simulate_args(&["--config", &missing]), &[&missing]);
}

#[test]
fn simulate_rejects_bad_profiles_and_tables() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = tempfile::tempdir().unwrap();
    let with_profile = |profile: &str, fragments: &[&str]| {
        let mut args = vec!["simulate", "--profile", profile];
        args.extend_from_slice(&QUICK);
        args.extend_from_slice(&["--out", "{OUT}"]);
        fails_cleanly(dir.path(), "F.csv", &args, fragments);
    };
    with_profile("sawtooth", &["sawtooth"]);

    let table = inputs.path().join("t.csv");
    std::fs::write(&table, "time,speed\n0,0\n0.02,0.5\n0.01,0.7\n").unwrap();
    let name = table.display().to_string();
    with_profile(&format!("table:{name}"), &[&name, "row 3"]);

    let table = inputs.path().join("text.csv");
    std::fs::write(&table, "time,speed\n0,0\n0.02,fast\n").unwrap();
    with_profile(&format!("table:{}", table.display()), &["fast"]);

    let table = inputs.path().join("fast.csv");
    std::fs::write(&table, "0,0\n0.02,80\n").unwrap();
    with_profile(&format!("table:{}", table.display()), &["80"]);

    with_profile(&format!("table:{}", inputs.path().join("none.csv").display()), &["none.csv"]);
}

#[test]
fn simulate_rejects_bad_duration_and_step() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |duration: &'static str, dt: &'static str| {
        vec!["simulate", "--profile", "constant", "--duration", duration, "--dt", dt, "--out", "{OUT}"]
    };
    fails_cleanly(d, "F.csv", &run("-1", "1e-3"), &["--duration", "-1"]);
    fails_cleanly(d, "F.csv", &run("0", "1e-3"), &["--duration"]);
    fails_cleanly(d, "F.csv", &run("0.01", "0"), &["--dt", "0"]);
    fails_cleanly(d, "F.csv", &run("0.01", "-1e-3"), &["--dt"]);
    fails_cleanly(d, "F.csv", &run("0.01", "0.1"), &["--dt"]);
    fails_cleanly(d, "F.csv", &run("nan", "1e-3"), &["--duration"]);
}

#[test]
fn simulate_with_an_unsupported_plot_extension_writes_nothing() {
    // A failed run must leave nothing half-done: neither the CSV nor the picture.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("F.csv");
    fails_cleanly(dir.path(), "F.jpg", &simulate_args(&["--plot", "{OUT}"]), &["jpg"]);
    assert!(!csv.exists(), "the CSV was written although the run failed");
    // Same with a CSV already there: it keeps its content.
    std::fs::write(&csv, "old\n").unwrap();
    fails_cleanly(dir.path(), "F.jpg", &simulate_args(&["--plot", "{OUT}"]), &["jpg"]);
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "old\n");
}

// ---------------------------------------------------------------------------------------------------
// modes
// ---------------------------------------------------------------------------------------------------

#[test]
fn modes_json_has_modes_and_derived_values_consistent_with_the_inertias() {
    let output = cmd().args(["modes", "--json"]).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let v: serde_json::Value = serde_json::from_slice(&output.stdout).expect("modes --json prints JSON");

    let modes = v["modes"].as_array().expect("modes array");
    assert_eq!(modes.len(), 5);
    let mut frequencies = Vec::new();
    for m in modes {
        let f = m["frequency_hz"].as_f64().expect("frequency_hz");
        let z = m["damping_ratio"].as_f64().expect("damping_ratio");
        let shape = m["shape"].as_array().expect("shape");
        assert_eq!(shape.len(), 5);
        assert!(shape.iter().all(|s| s.as_f64().is_some_and(f64::is_finite)));
        assert!(f > 0.0 && f.is_finite());
        assert!(z > 0.0 && z < 1.0, "damping ratio {z}");
        frequencies.push(f);
    }
    assert!(frequencies.windows(2).all(|w| w[0] <= w[1]), "not ascending: {frequencies:?}");

    let d = &v["derived"];
    let num = |x: &serde_json::Value, what: &str| x.as_f64().unwrap_or_else(|| panic!("derived {what} missing"));
    let kii = num(&d["hertz"]["inner"], "hertz.inner");
    let kio = num(&d["hertz"]["outer"], "hertz.outer");
    let kb_hertz = num(&d["hertz"]["ball"], "hertz.ball");
    let delta0 = num(&d["preload_deflection_m"], "preload_deflection_m");
    let kb = num(&d["ball_stiffness_n_per_m"], "ball_stiffness_n_per_m");
    let k_axial = num(&d["pair_axial_stiffness_n_per_m"], "pair_axial_stiffness_n_per_m");
    let k_radial = num(&d["pair_radial_stiffness_n_per_m"], "pair_radial_stiffness_n_per_m");
    let k_tilt = num(&d["pair_tilt_stiffness_n_m_per_rad"], "pair_tilt_stiffness_n_m_per_rad");
    let cage = num(&d["cage_ratio"], "cage_ratio");

    // docs/model.md §10's derived values (rounded there, so loose tolerances).
    let near = |x: f64, reference: f64, rel: f64, what: &str| {
        assert!((x / reference - 1.0).abs() < rel, "{what} = {x}, docs/model.md says ≈ {reference}")
    };
    near(kii, 2.00e10, 0.01, "k_ii");
    near(kio, 1.84e10, 0.01, "k_io");
    near(kb_hertz, 6.78e9, 0.01, "K_b");
    near(delta0, 2.01e-6, 0.01, "δ0");
    near(kb, 1.44e7, 0.01, "k_b");
    near(k_axial, 1.93e7, 0.01, "k_axial");
    near(k_radial, 1.34e8, 0.01, "k_radial");
    near(k_tilt, 2.07e4, 0.01, "k_tilt");
    // κ_c = ½(1 − (D_b/D_m) cos α_c) with the defaults.
    let kappa = 0.5 * (1.0 - 4.7625e-3 / 18e-3 * (15.0 * PI / 180.0).cos());
    assert!((cage - kappa).abs() < 1e-12, "cage_ratio {cage}, expected {kappa}");
    // docs/model.md §8's closed forms from the JSON's own k_b.
    let alpha = 15.0 * PI / 180.0;
    assert!((k_axial / (2.0 * 10.0 * kb * alpha.sin().powi(2)) - 1.0).abs() < 1e-9);
    assert!((k_radial / (10.0 * kb * alpha.cos().powi(2)) - 1.0).abs() < 1e-9);

    // The rocking pair: just below the rotor pinned at O, f = sqrt(k_tilt / I) / 2π with I₂ = 0.0547
    // (the lower, about the blade normal) and I₁ = 0.0365 (the higher), at the default angle α₀ = 0:
    // the first moment S couples each with a stiff translation (docs/model.md §3), by 0.2–0.4 %.
    let f_low = (k_tilt / 0.0547).sqrt() / (2.0 * PI);
    let f_high = (k_tilt / 0.0365).sqrt() / (2.0 * PI);
    assert!(frequencies[0] < f_low && (frequencies[0] / f_low - 1.0).abs() < 5e-3, "{} vs {f_low}", frequencies[0]);
    assert!(frequencies[1] < f_high && (frequencies[1] / f_high - 1.0).abs() < 5e-3, "{} vs {f_high}", frequencies[1]);
    near(frequencies[0], 97.64, 2e-4, "lower rocking mode");
    near(frequencies[1], 119.71, 2e-4, "upper rocking mode");
    near(frequencies[2], 622.8, 1e-3, "axial mode");
    near(frequencies[3], 1999.2, 1e-3, "radial mode");
    near(frequencies[4], 2197.0, 1e-3, "radial mode");
    // The axial mode couples with the tilt about t through m_p r: above sqrt(k_axial / m), below
    // sqrt(k_axial / (m − (m_p r)²/I₂)) (the tilt free).
    let (pinned, free) = ((k_axial / 1.5).sqrt() / (2.0 * PI), (k_axial / (1.5 - 0.117f64.powi(2) / 0.0547)).sqrt() / (2.0 * PI));
    assert!(pinned < frequencies[2] && frequencies[2] < free, "{} outside [{pinned}, {free}]", frequencies[2]);
    // Rocking damping ratios ≈ 0.029 and 0.036 (docs/model.md §10).
    let z0 = modes[0]["damping_ratio"].as_f64().unwrap();
    let z1 = modes[1]["damping_ratio"].as_f64().unwrap();
    assert!((z0 - 0.029).abs() < 0.001 && (z1 - 0.036).abs() < 0.001, "{z0}, {z1}");
}

#[test]
fn modes_follow_set_parameters() {
    // A 3 kg blade composes I₂ = I_st + J_bt + m_p (d² + r²) = 0.1399 kg m² (docs/model.md §3): the
    // lower rocking mode drops to just below sqrt(k_tilt / I₂), from 97.6 Hz.
    let output = cmd().args(["modes", "--json", "--set", "blade.mass=3"]).output().unwrap();
    assert!(output.status.success());
    let v: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let k_tilt = v["derived"]["pair_tilt_stiffness_n_m_per_rad"].as_f64().unwrap();
    let f = v["modes"][0]["frequency_hz"].as_f64().unwrap();
    let i2 = 0.0076 + 0.004511 + 3.0 * (0.17f64.powi(2) + 0.117f64.powi(2));
    let pinned = (k_tilt / i2).sqrt() / (2.0 * PI);
    assert!(f < pinned && (f / pinned - 1.0).abs() < 0.01, "{f} Hz against {pinned} Hz");
    assert!(f < 70.0, "a 3 kg blade moves the mode from 97.6 Hz: {f} Hz");

    let dir = tempfile::tempdir().unwrap();
    fails_cleanly(dir.path(), "unused", &["modes", "--set", "shaft.inertia_transverse=0"], &["shaft.inertia_transverse"]);
    // The rotor's old totals are refused, naming the parts that replace them.
    fails_cleanly(
        dir.path(),
        "renamed",
        &["modes", "--set", "rotor.inertia_normal=0.1"],
        &["rotor.inertia_normal", "blade.inertia_normal", "shaft.inertia_transverse", "derived.inertia_normal"],
    );
}

#[test]
fn modes_refuses_a_non_finite_angle_and_a_speed_out_of_range_naming_the_option() {
    let dir = tempfile::tempdir().unwrap();
    for angle in ["nan", "inf", "-inf"] {
        let value = angle.replace("nan", "NaN");
        fails_cleanly(
            dir.path(),
            "unused",
            &["modes", "--angle", angle],
            &[&format!("--angle = {value} is out of range: allowed any finite value [rad]")],
        );
    }
    for (speed, shown) in [("nan", "NaN"), ("inf", "inf"), ("-inf", "-inf"), ("1e5", "100000"), ("-10000.5", "-10000.5")] {
        fails_cleanly(
            dir.path(),
            "unused",
            &["modes", "--speed", speed],
            &[&format!("--speed = {shown} is out of range: allowed -10000 ≤ value ≤ 10000 [rad/s]")],
        );
    }
    // A preload > 0 the parameter table allows, but whose modes are lost in rounding: one line naming it.
    fails_cleanly(dir.path(), "unused", &["modes", "--set", "bearing.preload=1e-300"], &["no modal analysis", "bearing.preload"]);
}

#[test]
fn modes_at_the_speed_limit_keep_each_damping_ratio_with_its_shape() {
    // The blade's centre on the axis (r = 0) leaves the axial translation coupled to no tilt (C's
    // first row is m_p r [sin α, −cos α], docs/model.md §3), and the shaft part's polar inertia
    // keeps I_p at the default 0.0183 kg·m², so the forward whirl of the rocking pair still passes
    // the axial mode at 1e4 rad/s (670 against 571 Hz): where sorting both lists handed the axial
    // mode's ζ to a rocking mode.
    let json = |speed: &str| -> serde_json::Value {
        let decoupled = ["--set", "blade.radius=0", "--set", "shaft.inertia_polar=0.0183"];
        let output = cmd().args(["modes", "--json", "--speed", speed]).args(decoupled).output().unwrap();
        assert!(output.status.success(), "--speed {speed}: {}", String::from_utf8_lossy(&output.stderr));
        serde_json::from_slice(&output.stdout).unwrap()
    };
    let (rest, fast) = (json("0"), json("-10000"));
    // The axial mode is left alone by the gyroscopic term: the same ζ at rest and at −1e4 rad/s.
    let axial = |v: &serde_json::Value| v["modes"].as_array().unwrap().iter().find(|m| m["kind"] == "x (axial)").unwrap().clone();
    let (z0, z1) = (axial(&rest)["damping_ratio"].as_f64().unwrap(), axial(&fast)["damping_ratio"].as_f64().unwrap());
    assert!((z0 - z1).abs() <= 1e-9 * z0, "axial ζ {z0} at rest, {z1} at speed");
    // The rocking pair whirls backward (the lower) and forward; at rest it does not whirl.
    let whirl = |v: &serde_json::Value, k: usize| v["modes"][k]["whirl"].clone();
    assert_eq!((whirl(&fast, 0), whirl(&fast, 1)), (serde_json::json!("backward"), serde_json::json!("forward")));
    assert!(whirl(&rest, 0).is_null() && whirl(&rest, 1).is_null() && whirl(&fast, 2).is_null());
    assert_eq!(fast["shaft_speed_rad_s"].as_f64(), Some(-1e4));
}

// ---------------------------------------------------------------------------------------------------
// spectrum
// ---------------------------------------------------------------------------------------------------

/// Writes a CSV with `time` and the given columns at sample rate `fs`.
fn write_signal(path: &Path, fs: f64, n: usize, columns: &[(&str, &dyn Fn(f64) -> f64)]) {
    let mut text = String::from("time");
    for (name, _) in columns {
        text += &format!(",{name}");
    }
    text += "\n";
    for k in 0..n {
        let t = k as f64 / fs;
        text += &format!("{t}");
        for (_, f) in columns {
            text += &format!(",{}", f(t));
        }
        text += "\n";
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn spectrum_of_an_on_bin_sine_peaks_at_its_amplitude_and_frequency() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("F.csv");
    // fs = 1024 Hz, 2048 samples: bins every 0.5 Hz; f = 37.5 Hz sits on bin 75.
    let (fs, n, amplitude, f0) = (1024.0, 2048, 2.5, 37.5);
    let sine = |t: f64| amplitude * (2.0 * PI * f0 * t).sin();
    let other = |t: f64| 0.1 * (2.0 * PI * 100.0 * t).cos() + 3.0;
    write_signal(&input, fs, n, &[("Fy", &sine), ("Fz", &other)]);
    let out = dir.path().join("S.csv");
    cmd().args(["spectrum", "--in"]).arg(&input).args(["--channels", "Fy", "--out"]).arg(&out).assert().success();

    let s = Table::read(&out);
    assert_eq!(s.headers, ["frequency_hz", "Fy"]);
    let (freq, amp) = (s.column("frequency_hz"), s.column("Fy"));
    assert_eq!(freq.len(), n / 2 + 1, "single-sided: N/2 + 1 bins");
    assert_eq!(freq[0], 0.0);
    assert!((freq[1] - fs / n as f64).abs() < 1e-12);
    let (k, peak) = amp.iter().enumerate().fold((0, 0.0), |b, (k, &a)| if a > b.1 { (k, a) } else { b });
    assert!((freq[k] - f0).abs() < 1e-6, "peak at {} Hz", freq[k]);
    assert!((peak - amplitude).abs() < 1e-6, "peak {peak}, expected {amplitude}");

    // Two channels, with the mean removed: Fz shows 0.1 at 100 Hz and nothing at 0 Hz.
    let out2 = dir.path().join("S2.csv");
    cmd().args(["spectrum", "--in"]).arg(&input).args(["--channels", "Fy,Fz", "--out"]).arg(&out2).assert().success();
    let s2 = Table::read(&out2);
    assert_eq!(s2.headers, ["frequency_hz", "Fy", "Fz"]);
    let fz = s2.column("Fz");
    assert!(fz[0].abs() < 1e-9, "mean not removed: {}", fz[0]);
    let k100 = s2.column("frequency_hz").iter().position(|f| (*f - 100.0).abs() < 1e-9).unwrap();
    assert!((fz[k100] - 0.1).abs() < 1e-6, "{}", fz[k100]);
    assert_eq!(s2.column("Fy"), amp);
}

#[test]
fn spectrum_rejects_unknown_channels_and_non_uniform_time() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = tempfile::tempdir().unwrap();
    let input = inputs.path().join("F.csv");
    let sine = |t: f64| (2.0 * PI * 10.0 * t).sin();
    write_signal(&input, 256.0, 256, &[("Fy", &sine)]);
    let input_s = input.display().to_string();
    fails_cleanly(dir.path(), "S.csv", &["spectrum", "--in", &input_s, "--channels", "Fq", "--out", "{OUT}"], &["Fq"]);
    fails_cleanly(
        dir.path(),
        "S.csv",
        &["spectrum", "--in", &input_s, "--channels", "Fy", "--out", "{OUT}", "--plot", "{DIR}/S.jpg"],
        &["jpg"],
    );

    let jittered = inputs.path().join("J.csv");
    let mut text = String::from("time,Fy\n");
    for k in 0..256 {
        let t = k as f64 / 256.0 + if k == 100 { 1e-3 } else { 0.0 };
        text += &format!("{t},{}\n", (2.0 * PI * 10.0 * t).sin());
    }
    std::fs::write(&jittered, text).unwrap();
    let j = jittered.display().to_string();
    fails_cleanly(dir.path(), "S.csv", &["spectrum", "--in", &j, "--channels", "Fy", "--out", "{OUT}"], &[&j, "uniform"]);

    let missing = inputs.path().join("missing.csv").display().to_string();
    fails_cleanly(dir.path(), "S.csv", &["spectrum", "--in", &missing, "--out", "{OUT}"], &[&missing]);
}

// ---------------------------------------------------------------------------------------------------
// params
// ---------------------------------------------------------------------------------------------------

#[test]
fn params_lists_every_parameter() {
    let output = cmd().arg("params").output().unwrap();
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).unwrap();
    let first_words: Vec<&str> = text.lines().filter_map(|l| l.split_whitespace().next()).collect();
    for spec in PARAMETER_TABLE {
        assert!(first_words.contains(&spec.name), "params does not list {}", spec.name);
    }
    // Defaults appear with their names, e.g. the 10 balls and the DB arrangement.
    let line = |name: &str| text.lines().find(|l| l.split_whitespace().next() == Some(name)).unwrap();
    assert_eq!(line("bearing.balls").split_whitespace().nth(2), Some("10"));
    assert!(line("bearing.arrangement").contains("DB"));
}

#[test]
fn params_markdown_is_a_table() {
    let output = cmd().args(["params", "--markdown"]).output().unwrap();
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    assert!(lines.len() >= PARAMETER_TABLE.len() + 2);
    let cells = |l: &str| -> Vec<String> {
        assert!(l.starts_with('|') && l.ends_with('|'), "not a table row: {l}");
        l[1..l.len() - 1].split('|').map(|c| c.trim().to_string()).collect()
    };
    let header = cells(lines[0]);
    assert!(header.iter().any(|h| h == "name"), "{header:?}");
    let separator = cells(lines[1]);
    assert_eq!(separator.len(), header.len());
    assert!(separator.iter().all(|c| c.len() >= 3 && c.chars().all(|ch| ch == '-' || ch == ':')), "{}", lines[1]);
    let mut names = Vec::new();
    for l in &lines[2..] {
        let c = cells(l);
        assert_eq!(c.len(), header.len(), "row with the wrong number of cells: {l}");
        names.push(c[0].trim_matches('`').to_string());
    }
    // The shutter's parameters, then the pointing model's controls.
    let expected: Vec<String> = PARAMETER_TABLE
        .iter()
        .map(|s| s.name.to_string())
        .chain(shutter_model::pointing::POINTING_CONTROLS.iter().map(|c| c.name.to_string()))
        .collect();
    assert_eq!(names, expected);
}

// ---------------------------------------------------------------------------------------------------
// waterfall
// ---------------------------------------------------------------------------------------------------

const PLATE: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];

fn assert_png(path: &Path) {
    let png = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(png.len() > 1000, "{} is too small", path.display());
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{} is not a PNG", path.display());
}

/// orders.csv: header and (speed, order, frequency, periods, six channel amplitudes) rows.
fn read_orders(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines.map(|l| l.split(',').map(str::to_string).collect()).collect();
    (header, rows)
}

#[test]
fn waterfall_writes_the_pictures_and_the_order_table() {
    let dir = tempfile::tempdir().unwrap();
    let out: PathBuf = dir.path().join("wf");
    let output = cmd()
        .args(["waterfall", "--speeds", "0.5,1.0", "--settle", "0.05", "--record", "4", "--sample-rate", "256", "--out"])
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    // At constant speed without ripple M_x = −I_p ω̇ is identically zero (docs/model.md §7): there is no
    // colour scale for it, so no Mx picture (the run says so); the other five are drawn.
    for ch in PLATE.iter().filter(|c| **c != "Mx") {
        assert_png(&out.join(format!("waterfall_{ch}.png")));
    }
    assert!(!out.join("waterfall_Mx.png").exists());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("Mx"), "the run should say why Mx has no picture: {stdout}");

    let (header, rows) = read_orders(&out.join("orders.csv"));
    assert_eq!(header[..4], ["speed_rad_s", "order", "frequency_hz", "periods"]);
    assert_eq!(header[4..], PLATE);
    assert!(!rows.is_empty());
    let mut speeds = Vec::new();
    for row in &rows {
        assert_eq!(row.len(), header.len(), "{row:?}");
        let w: f64 = row[0].parse().unwrap();
        let f: f64 = row[2].parse().unwrap();
        // Whole periods of the tracked order (revolutions for the shaft's orders) that fit in 4 s.
        let hz_per_rad_s = f / w;
        let periods = (4.0 * tracking_period_hz(hz_per_rad_s, w) + 1e-9).floor();
        assert_eq!(row[3], format!("{periods}"), "{row:?}");
        let amplitudes: Vec<f64> = row[4..].iter().map(|a| a.parse().unwrap()).collect();
        assert!(w == 0.5 || w == 1.0, "speed {w}");
        assert!((0.0..=128.0).contains(&f), "frequency {f}");
        assert!(amplitudes.iter().all(|a| a.is_finite() && *a >= 0.0), "{row:?}");
        assert_eq!(amplitudes[3], 0.0, "Mx must be zero at constant speed: {row:?}");
        speeds.push(w);
    }
    assert!(speeds.contains(&0.5) && speeds.contains(&1.0), "{speeds:?}");
    assert_eq!(speeds.iter().filter(|w| **w == 0.5).count(), rows.len() / 2, "same orders at each speed");
    let mut expected: Vec<String> = PLATE.iter().filter(|c| **c != "Mx").map(|c| format!("waterfall_{c}.png")).collect();
    expected.push("orders.csv".into());
    expected.push(".waterfall-pictures".into());
    expected.sort();
    assert_eq!(entries(&out), expected, "nothing else in the folder");
}

#[test]
fn waterfall_with_speed_ripple_draws_all_six_channels() {
    // With a drive ripple ω̇ ≠ 0, so M_x = −I_p ω̇ has a spectrum and gets its picture; the ripple
    // order appears in orders.csv.
    let dir = tempfile::tempdir().unwrap();
    let out: PathBuf = dir.path().join("wf");
    cmd()
        .args(["waterfall", "--speeds", "0.5,1.0", "--settle", "0.05", "--record", "4", "--sample-rate", "128"])
        .args(["--set", "drive.ripple_amplitude=0.01", "--set", "drive.ripple_order=4", "--quiet", "--out"])
        .arg(&out)
        .assert()
        .success();
    for ch in PLATE {
        assert_png(&out.join(format!("waterfall_{ch}.png")));
    }
    let (_, rows) = read_orders(&out.join("orders.csv"));
    assert!(rows.iter().any(|r| r[1].contains("ripple")), "{rows:?}");
    assert!(rows.iter().any(|r| r[7].parse::<f64>().unwrap() > 0.0), "Mx should not be zero with ripple");
}

#[test]
fn waterfall_rejects_an_unknown_format() {
    let dir = tempfile::tempdir().unwrap();
    fails_cleanly(
        dir.path(),
        "wf",
        &["waterfall", "--speeds", "0.5", "--settle", "0.05", "--record", "0.1", "--format", "jpg", "--out", "{OUT}", "--quiet"],
        &["jpg"],
    );
}

/// A write that fails half-way (the file-size limit of `ulimit -f` strikes after 64 KiB of a
/// 2.5 MB CSV, with SIGXFSZ ignored so write() returns EFBIG): the old file stays whole and no
/// temporary file is left beside it. A plain write would have truncated the old file first.
#[cfg(target_os = "linux")]
#[test]
fn a_write_that_fails_half_way_leaves_the_old_file_whole_and_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("stroke.csv");
    let known = "time,Fx\n0,0\n";
    std::fs::write(&out, known).unwrap();
    let cli = assert_cmd::cargo::cargo_bin("shutter-fmu");
    let script = format!("trap '' XFSZ; ulimit -f 64; exec '{}' simulate --duration 1 --dt 1e-4 --out '{}'", cli.display(), out.display());
    let run = std::process::Command::new("bash").arg("-c").arg(&script).output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "the write must fail under the size limit: {stderr}");
    assert!(stderr.contains("stroke.csv") && stderr.contains("File too large"), "the error names the file and the cause: {stderr}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), known, "the old file was damaged");
    assert_eq!(entries(dir.path()), ["stroke.csv"], "a temporary file was left behind");
    // Without the limit the same command replaces the file.
    let fine = cmd().args(["simulate", "--duration", "1", "--dt", "1e-4", "--out"]).arg(&out).output().unwrap();
    assert!(fine.status.success());
    assert!(std::fs::metadata(&out).unwrap().len() > 64 * 1024);
}

#[test]
fn spectrum_around_each_impact_of_a_stroke_finds_it_in_the_record() {
    let dir = tempfile::tempdir().unwrap();
    let stroke = dir.path().join("stroke.csv");
    cmd().args(["simulate", "--out"]).arg(&stroke).assert().success();
    let d = shutter_model::rotor::parameters::Parameters::default().drive;
    let stop = d.start_time + d.accel_time + d.hold_time + d.decel_time;
    let mut grids = Vec::new();
    for (event, at) in [("start", d.start_time), ("stop", stop)] {
        let out = dir.path().join(format!("{event}.csv"));
        let run = cmd().args(["spectrum", "--in"]).arg(&stroke).args(["--event", event, "--out"]).arg(&out).output().unwrap();
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let said = String::from_utf8_lossy(&run.stdout).to_string();
        // The impact where the drive put it (to a sample), analysed from 20 ms before it for 0.3 s.
        let line = said.lines().next().unwrap();
        let found: f64 = line.strip_prefix(&format!("{event} impact at ")).and_then(|r| r.strip_suffix(" s")).unwrap().parse().unwrap();
        assert!((found - at).abs() <= 1.5e-4, "{event}: {said}");
        assert!(said.contains("3001 samples"), "{said}");
        grids.push(Table::read(&out).column("frequency_hz").to_vec());
    }
    assert_eq!(grids[0], grids[1], "both impacts on one frequency grid, to be compared bin by bin");
    assert!((grids[0][1] - 1.0 / 0.3).abs() < 0.01);
    // A span past the record's end, a record without the speed, one that never stops.
    fails_cleanly(
        dir.path(),
        "x.csv",
        &["spectrum", "--in", stroke.to_str().unwrap(), "--event", "stop", "--span", "1", "--out", "{OUT}"],
        &["--span 1", "stop impact at 2.12 s", "≤ 0.32 s"],
    );
    let constant = dir.path().join("constant.csv");
    cmd().args(["simulate", "--profile", "constant", "--speed", "1", "--duration", "0.2", "--out"]).arg(&constant).assert().success();
    fails_cleanly(
        dir.path(),
        "x.csv",
        &["spectrum", "--in", constant.to_str().unwrap(), "--event", "start", "--out", "{OUT}"],
        &["does not leave rest and come back to it"],
    );
    let loads = dir.path().join("loads.csv");
    std::fs::write(&loads, (0..64).map(|i| format!("{},{}\n", i as f64 * 1e-3, i)).fold("time,Fy\n".to_string(), |s, l| s + &l)).unwrap();
    fails_cleanly(
        dir.path(),
        "x.csv",
        &["spectrum", "--in", loads.to_str().unwrap(), "--channels", "Fy", "--event", "stop", "--out", "{OUT}"],
        &["--event needs the shaft.speed column"],
    );
}

#[test]
fn spectrum_psd_tables_the_band_rms_and_checks_it_against_the_record() {
    // One tone per decade band: 5, 50 and 500 Hz at 1, 0.3 and 0.1 N, 16 s at 4096 Hz.
    let dir = tempfile::tempdir().unwrap();
    let record = |path: &Path, tones: &[(f64, f64)]| {
        let mut text = String::from("time,Fy\n");
        for i in 0..(16 * 4096) {
            let t = i as f64 / 4096.0;
            let y: f64 = tones.iter().map(|(f, a)| a * (2.0 * PI * f * t).sin()).sum();
            text += &format!("{t},{y}\n");
        }
        std::fs::write(path, text).unwrap();
    };
    let decades = dir.path().join("decades.csv");
    record(&decades, &[(5.0, 1.0), (50.0, 0.3), (500.0, 0.1)]);
    let out = dir.path().join("psd.csv");
    let run =
        cmd().args(["spectrum", "--in"]).arg(&decades).args(["--channels", "Fy", "--psd", "4096", "--out"]).arg(&out).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let said = String::from_utf8_lossy(&run.stdout).to_string();
    let row: Vec<f64> =
        said.lines().find(|l| l.starts_with("Fy ")).unwrap().split_whitespace().skip(1).map(|v| v.parse().unwrap()).collect();
    let rms = (0.5f64 * (1.0 + 0.09 + 0.01)).sqrt();
    for (band, tone) in row.iter().zip([1.0, 0.3, 0.1]) {
        assert!((band / (tone / 2f64.sqrt()) - 1.0).abs() < 0.02, "{said}");
    }
    assert!((row[4] / rms - 1.0).abs() < 0.01 && (row[5] / rms - 1.0).abs() < 1e-3, "total and time-domain RMS: {said}");
    assert!(!said.contains("the PSD holds"), "{said}");
    // The CSV's cumulative RMS ends at the total.
    let table = Table::read(&out);
    let cumulative = table.column("Fy_cumulative_rms");
    assert!((cumulative[cumulative.len() - 1] / row[4] - 1.0).abs() < 1e-4);
    // A 0.2 Hz line is below the 1 Hz resolution of 4096-sample segments: said, with the share kept.
    let slow = dir.path().join("slow.csv");
    record(&slow, &[(0.2, 1.0), (50.0, 0.1)]);
    let said = String::from_utf8_lossy(
        &cmd().args(["spectrum", "--in"]).arg(&slow).args(["--channels", "Fy", "--psd", "4096"]).output().unwrap().stdout,
    )
    .to_string();
    assert!(said.contains("Fy: the PSD holds") && said.contains("below Δf = 1 Hz"), "{said}");
}

#[test]
fn chain_psd_tables_where_the_jitter_lies_and_adds_up_to_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("chain.csv");
    // One segment over the whole exposure (2421 samples at 1 ms; 2420 of them) without a taper:
    // Parseval makes the total the record's RMS, and the record's RMS is the model's jitter.
    let run = cmd().args(["chain", "--psd", "2420", "--window", "uniform", "--out"]).arg(&out).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let said = String::from_utf8_lossy(&run.stdout).to_string();
    let jitter: Vec<f64> = said
        .split("jitter RMS ")
        .nth(1)
        .unwrap()
        .split(" mas")
        .take(2)
        .map(|v| v.split_whitespace().last().unwrap().parse::<f64>().unwrap() * 1e-3)
        .collect();
    for (axis, name) in ["los.x", "los.y"].iter().enumerate() {
        let row: Vec<f64> =
            said.lines().find(|l| l.starts_with(name)).unwrap().split_whitespace().skip(1).map(|v| v.parse().unwrap()).collect();
        let (total, rms) = (row[4], row[5]);
        assert!((total / rms - 1.0).abs() < 0.01, "{name}: {said}");
        assert!((rms / jitter[axis] - 1.0).abs() < 0.01, "{name}: the record's RMS {rms} against the model's jitter {}", jitter[axis]);
        assert!(row[0] > row[1] && row[0] > row[2], "{name}: the stroke's jitter lies below 10 Hz: {said}");
    }
    assert!(!said.contains("the PSD holds"), "{said}");
    // Short segments lose the slow part, and say so; segments longer than the exposure are refused.
    let said = String::from_utf8_lossy(&cmd().args(["chain", "--psd", "256", "--out"]).arg(&out).output().unwrap().stdout).to_string();
    assert!(said.contains("los.x: the PSD holds"), "{said}");
    fails_cleanly(dir.path(), "x.csv", &["chain", "--psd", "5000", "--out", "{OUT}"], &["--psd 5000", "allowed 8 ≤ --psd ≤ 2421"]);
}

// ---------------------------------------------------------------------------------------------------
// inputs checked for meaning (issue 16)
// ---------------------------------------------------------------------------------------------------

/// Runs the command; returns (success, stdout, stderr).
fn run(args: &[&str]) -> (bool, String, String) {
    let output = cmd().args(args).output().unwrap();
    (output.status.success(), String::from_utf8_lossy(&output.stdout).to_string(), String::from_utf8_lossy(&output.stderr).to_string())
}

#[test]
fn a_speed_table_header_names_its_units_and_they_are_converted() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("rpm.csv");
    // 0 → 7.2 rpm over 50 ms, held to 100 ms: 0.754 rad/s, and a 0.4 s run (the end + 0.3 s).
    std::fs::write(&table, "# a ramp\ntime_ms,speed_rpm\n0,0\n50,7.2\n100,7.2\n").unwrap();
    let t = simulate(dir.path(), &["--profile", &format!("table:{}", table.display()), "--dt", "1e-3"]);
    let (time, speed) = (t.column("time"), t.column("shaft.speed"));
    assert_eq!(t.rows(), 401, "the run is 0.4 s long");
    assert!((time[t.rows() - 1] - 0.4).abs() < 1e-12);
    let held = 7.2 * PI / 30.0;
    assert!((speed[100] - held).abs() < 1e-9 * held, "{} against {held}", speed[100]);
    assert!((speed[25] - held / 2.0).abs() < 1e-9 * held, "halfway up the ramp: {}", speed[25]);

    let degrees = dir.path().join("deg.csv");
    std::fs::write(&degrees, "time_s,speed_deg_s\n0,45\n0.01,45\n").unwrap();
    let t = simulate(dir.path(), &["--profile", &format!("table:{}", degrees.display()), "--dt", "1e-3", "--duration", "0.01"]);
    assert!(t.column("shaft.speed").iter().all(|w| (w - PI / 4.0).abs() < 1e-12));
}

#[test]
fn a_speed_table_with_unknown_units_or_one_row_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = tempfile::tempdir().unwrap();
    let with_table = |name: &str, text: &str, fragments: &[&str]| {
        let table = inputs.path().join(name);
        std::fs::write(&table, text).unwrap();
        let profile = format!("table:{}", table.display());
        fails_cleanly(dir.path(), "F.csv", &["simulate", "--profile", &profile, "--out", "{OUT}"], fragments);
    };
    with_table("hz.csv", "time_s,speed_hz\n0,0\n1,1\n", &["hz.csv", "speed_hz", "speed_rpm"]);
    with_table("min.csv", "time_min,speed\n0,0\n1,1\n", &["time_min", "time_ms"]);
    with_table("one.csv", "time_s,speed_rad_s\n0,0.75\n", &["one row", "--profile constant"]);
    with_table("three.csv", "0,0,1\n1,1,1\n", &["line 1", "two numbers"]);
    // A table whose end makes the default run too long names the table's end, not a --duration
    // the user never gave.
    let (ok, _, said) = {
        let table = inputs.path().join("ms_as_s.csv");
        std::fs::write(&table, "0,0\n100000,0.5\n").unwrap();
        run(&["simulate", "--profile", &format!("table:{}", table.display()), "--out", &dir.path().join("F.csv").display().to_string()])
    };
    assert!(!ok && said.contains("ends at 100000 s") && said.contains("give --duration") && !said.contains("--duration ="), "{said}");
}

#[test]
fn a_run_too_large_to_write_is_refused_before_it_starts() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 2.42 s at 1 ns: 2.4e9 rows, hundreds of GB.
    fails_cleanly(d, "F.csv", &["simulate", "--dt", "1e-9", "--out", "{OUT}"], &["--dt 1e-9", "rows", "GB", "allowed ≤ 2e7 rows"]);
    // 1000 s at 0.1 ms: 1e7 rows, 3.4 GB: refused unless --force.
    fails_cleanly(
        d,
        "F.csv",
        &["simulate", "--profile", "constant", "--duration", "1000", "--dt", "1e-4", "--out", "{OUT}"],
        &["1.000e7 rows", "3.4 GB", "--force"],
    );
}

#[test]
fn bearing_limits_are_warned_of() {
    let dir = tempfile::tempdir().unwrap();
    // ±50 rad/s every 0.1 ms: thousands of newtons on a ball and the shaft out of its preload.
    let table = dir.path().join("steps.csv");
    let rows: String = (0..100).map(|i| format!("{},{}\n", i as f64 * 1e-4, if i % 2 == 1 { 50 } else { -50 })).collect();
    std::fs::write(&table, format!("time_s,speed_rad_s\n{rows}")).unwrap();
    let out = dir.path().join("F.csv").display().to_string();
    let (ok, _, said) = run(&["simulate", "--profile", &format!("table:{}", table.display()), "--duration", "0.01", "--out", &out]);
    assert!(ok, "{said}");
    assert!(said.contains("warning: balls lost contact"), "{said}");
    assert!(said.contains("exceeds the balls' static capacity"), "{said}");
    // The warnings come from the run's own figures: the smallest deflection is negative and the
    // largest load above the capacity the command names.
    let t = Table::read(Path::new(&out));
    assert!(t.column("bearing.min_deflection").iter().any(|d| *d < 0.0));
    let capacity: f64 = said.split("static capacity ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(t.column("bearing.max_ball_load").iter().any(|q| *q > capacity));

    // The default stroke stays within both: no warning.
    let (ok, _, said) = run(&["simulate", "--out", &out]);
    assert!(ok && !said.contains("warning"), "{said}");
}

/// Runs `simulate` with `args` (a short run unless they say otherwise) and returns standard error;
/// the run must succeed.
fn simulate_stderr(dir: &Path, args: &[&str]) -> String {
    let out = dir.join("F.csv").display().to_string();
    let mut all = vec!["simulate"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--dt", "1e-3", "--out", &out]);
    let (ok, _, said) = run(&all);
    assert!(ok, "{args:?}: {said}");
    said
}

#[test]
fn a_speed_table_whose_numbers_look_like_ms_or_rpm_is_warned_of() {
    let dir = tempfile::tempdir().unwrap();
    let table = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        format!("table:{}", path.display())
    };
    // The default stroke in milliseconds under the generic header: it would run for 2120 s.
    let ms = table("ms.csv", "time,speed\n0,0\n100,0\n110,0.75\n2110,0.75\n2120,0\n");
    let said = simulate_stderr(dir.path(), &["--profile", &ms, "--duration", "0.01"]);
    assert!(
        said.contains(&format!(
            "warning: {}: the time column 'time' ends at 2120 s and every step is 1 s or more: that looks like milliseconds \
             (a stroke takes about 2 s); if it is, name the column time_ms, and if it is seconds, name it time_s",
            dir.path().join("ms.csv").display()
        )),
        "{said}"
    );
    assert_eq!(said.matches("warning").count(), 1, "{said}");
    // The operating speed in rpm without a header: read as 7.2 rad/s.
    let rpm = table("rpm.csv", "0,0\n0.1,7.2\n0.2,7.2\n");
    let said = simulate_stderr(dir.path(), &["--profile", &rpm, "--duration", "0.01"]);
    assert!(
        said.contains(
            "the speed column (no header: read as rad/s) peaks at 7.2 rad/s, above 5 rad/s (the shutter runs at 0.75 rad/s, \
             7.2 rpm): that looks like rpm; if it is, name the column speed_rpm, and if it is rad/s, name it speed_rad_s"
        ),
        "{said}"
    );
    assert_eq!(said.matches("warning").count(), 1, "{said}");
    // The same numbers under headers that name their units, and a plain stroke in s and rad/s: quiet.
    for good in [
        table("named.csv", "time_ms,speed_rpm\n0,0\n100,0\n110,7.2\n2110,7.2\n2120,0\n"),
        table("seconds.csv", "time_s,speed_rad_s\n0,0\n100,0\n110,7.2\n2110,7.2\n2120,0\n"),
        table("stroke.csv", "time,speed\n0,0\n0.1,0\n0.11,0.75\n2.11,0.75\n2.12,0\n"),
        table("bare.csv", "0,0\n0.1,2\n0.2,-2\n"),
    ] {
        let said = simulate_stderr(dir.path(), &["--profile", &good, "--duration", "0.01"]);
        assert!(!said.contains("warning"), "{good}: {said}");
    }
    // Beyond the speed range a table is refused; a generic header gets the rpm hint.
    let inputs = tempfile::tempdir().unwrap();
    let fast = inputs.path().join("fast.csv");
    std::fs::write(&fast, "time,speed\n0,0\n0.02,72\n").unwrap();
    let profile = format!("table:{}", fast.display());
    fails_cleanly(
        dir.path(),
        "G.csv",
        &["simulate", "--profile", &profile, "--out", "{OUT}"],
        &["72", "if the column is in rpm, name it speed_rpm"],
    );
}

#[test]
fn waterfall_warns_of_the_parameters_its_runs_replace_or_do_not_read() {
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        let out = dir.path().join("wf");
        let base = ["waterfall", "--speeds", "0.5", "--settle", "0", "--record", "14", "--sample-rate", "512", "--quiet", "--out"];
        let o = cmd().args(base).arg(&out).args(extra).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stderr).unwrap()
    };
    let said = run(&["--set", "drive.speed=1", "--set", "drive.accel_time=0.02"]);
    assert!(said.contains("warning: drive.speed = 1 is not used: waterfall runs at each speed of --speeds"), "{said}");
    assert!(
        said.contains("warning: drive.accel_time = 0.02 is not used: --run constant runs at constant speed and does not read it"),
        "{said}"
    );
    // Strokes read the stroke's times; the speed still comes from --speeds.
    let said = run(&["--run", "stroke", "--set", "drive.speed=1", "--set", "drive.accel_time=0.02"]);
    assert!(said.contains("warning: drive.speed = 1 is not used"), "{said}");
    assert!(!said.contains("drive.accel_time"), "{said}");
    assert!(!run(&[]).contains("warning"), "the defaults leave nothing unread");
}

#[test]
fn parameters_the_profile_does_not_read_are_warned_of() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let said = simulate_stderr(d, &["--profile", "constant", "--set", "drive.accel_time=0.02", "--duration", "0.01"]);
    assert!(
        said.contains("warning: drive.accel_time = 0.02 is not used: --profile constant does not read it, only --profile trapezoid does"),
        "{said}"
    );
    let table = d.join("t.csv");
    std::fs::write(&table, "time,speed\n0,0\n0.01,0.5\n").unwrap();
    let profile = format!("table:{}", table.display());
    let said = simulate_stderr(d, &["--profile", &profile, "--speed", "1", "--set", "drive.hold_time=1"]);
    assert!(said.contains(&format!("warning: drive.speed = 1 is not used: --profile {profile} takes its speeds from the table")), "{said}");
    assert!(
        said.contains(&format!("warning: drive.hold_time = 1 is not used: --profile {profile} takes its speeds from the table")),
        "{said}"
    );
    let rk4 = ["--set", "solver.method=rk4", "--set", "solver.max_step=1e-4"];
    let said = simulate_stderr(d, &[&rk4[..], &["--profile", "constant", "--duration", "0.01", "--set", "solver.tolerance=1e-7"]].concat());
    assert!(
        said.contains(
            "warning: solver.tolerance = 1e-7 is not used: solver.method = rk4 steps by solver.max_step and reads no tolerance \
             (adaptive or rosenbrock do)"
        ),
        "{said}"
    );
    let said = simulate_stderr(d, &["--set", "drive.ripple_phase=0.5", "--duration", "0.01"]);
    assert!(
        said.contains("warning: drive.ripple_phase = 0.5 is not used: drive.ripple_amplitude = 0: there is no ripple to shape"),
        "{said}"
    );
    // What each profile reads, set: nothing to tell.
    for args in [
        &["--profile", "constant", "--set", "drive.speed=1", "--duration", "0.01"][..],
        &["--profile", "constant", "--speed", "1", "--duration", "0.01"],
        &["--set", "drive.accel_time=0.02", "--set", "drive.speed=1", "--duration", "0.01"],
        &["--set", "drive.ripple_amplitude=0.01", "--set", "drive.ripple_order=3", "--duration", "0.01"],
        &[&rk4[..], &["--profile", "constant", "--duration", "0.01"]].concat(),
    ] {
        let said = simulate_stderr(d, args);
        assert!(!said.contains("warning"), "{args:?}: {said}");
    }
}

#[test]
fn the_last_sample_of_a_run_that_ends_on_the_grid_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    // 23000 × 1e-4 rounds to 2.3000000000000003 > 2.3, and 13000 × 1e-4 to 1.3 exactly: both keep
    // their end.
    for (duration, rows) in [("2.3", 23001), ("1.3", 13001)] {
        let t = simulate(dir.path(), &["--profile", "constant", "--duration", duration, "--dt", "1e-4"]);
        assert_eq!(t.rows(), rows, "--duration {duration}");
        assert_eq!(t.column("time")[rows - 1], duration.parse::<f64>().unwrap());
    }
    // The default stroke ends at 2.12 + 0.3 s, which is 2.4199999999999995 in floating point.
    let out = dir.path().join("stroke.csv");
    let said = String::from_utf8_lossy(&cmd().args(["simulate", "--out"]).arg(&out).output().unwrap().stdout).to_string();
    let t = Table::read(&out);
    assert_eq!(t.rows(), 24201);
    assert!(said.starts_with("simulated 2.42 s (24201 samples)"), "no rounding noise in the report: {said}");
}

#[test]
fn parameter_files_are_read_like_set_assignments() {
    let dir = tempfile::tempdir().unwrap();
    let config = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.display().to_string()
    };
    // A choice by its index, as --set takes it.
    let by_index = config("df.toml", "[bearing]\narrangement = 1\n");
    let (ok, from_file, said) = run(&["modes", "--json", "--config", &by_index]);
    assert!(ok, "{said}");
    let (_, from_set, _) = run(&["modes", "--json", "--set", "bearing.arrangement=1"]);
    let (_, by_label, _) = run(&["modes", "--json", "--set", "bearing.arrangement=DF"]);
    let (_, default, _) = run(&["modes", "--json"]);
    assert_eq!(from_file, from_set);
    assert_eq!(from_file, by_label);
    assert_ne!(from_file, default, "DF changes the tilt modes");

    let out = tempfile::tempdir().unwrap();
    let refused = |file: &str, fragments: &[&str]| fails_cleanly(out.path(), "F.csv", &simulate_args(&["--config", file]), fragments);
    refused(&config("fifty.toml", "[bearing]\npreload = 'fifty'\n"), &["bearing.preload", "'fifty'", "[N]", "0 < value ≤ 1000000"]);
    refused(&config("low.toml", "[bearing]\npreload = -0.5\n"), &["bearing.preload = -0.5", "0 < value"]);
    refused(&config("near.toml", "[bearing]\npreloads = 80\n"), &["'bearing.preloads'", "did you mean bearing.preload?"]);
    refused(&config("section.toml", "[bearings]\npreload = 80\n"), &["[bearings]", "did you mean [bearing]?"]);
    refused(&config("flat.toml", "preload = 80\n"), &["'preload' is not a section"]);
    refused(&config("bool.json", "{\"bearing\": {\"preload\": true}}"), &["bearing.preload", "'true'", "[N]"]);
    refused(&config("label.json", "{\"bearing\": {\"arrangement\": \"XY\"}}"), &["bearing.arrangement", "DB, DF"]);
}

#[test]
fn near_miss_names_on_the_command_line_get_a_suggestion() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fails_cleanly(d, "F.csv", &simulate_args(&["--set", "Bearing.Preload=80"]), &["did you mean bearing.preload?"]);
    fails_cleanly(d, "F.csv", &simulate_args(&["--set", "preload=80"]), &["did you mean bearing.preload?"]);
    fails_cleanly(d, "F.csv", &simulate_args(&["--set", "bearing.balz=12"]), &["did you mean bearing.balls?"]);
    // Nothing close: no guess.
    let out = d.join("F.csv").display().to_string();
    let (ok, _, said) = run(&["simulate", "--set", "telescope.focal_length=12", "--out", &out]);
    assert!(!ok && said.contains("telescope.focal_length") && !said.contains("did you mean"), "{said}");
}

#[test]
fn a_missing_required_argument_is_named() {
    let (ok, _, said) = run(&["simulate"]);
    assert!(!ok && said.contains("--out <FILE>") && said.lines().count() == 1, "{said}");
    let (ok, _, said) = run(&["spectrum", "--channels", "Fy"]);
    assert!(!ok && said.contains("--in <FILE>"), "{said}");
}

#[test]
fn spectrum_and_waterfall_options_are_checked_against_their_own_messages() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = tempfile::tempdir().unwrap();
    let input = inputs.path().join("F.csv");
    write_signal(&input, 256.0, 256, &[("Fy", &|t: f64| (2.0 * PI * 10.0 * t).sin())]);
    let input = input.display().to_string();
    for speed in ["nan", "inf", "-60"] {
        fails_cleanly(
            dir.path(),
            "S.csv",
            &["spectrum", "--in", &input, "--channels", "Fy", "--speed", speed, "--out", "{OUT}"],
            &["--speed", "-50 ≤ value ≤ 50"],
        );
    }
    let waterfall = |extra: &[&str], fragments: &[&str]| {
        let mut args = vec!["waterfall", "--quiet", "--sample-rate", "256", "--out", "{OUT}"];
        args.extend_from_slice(extra);
        fails_cleanly(dir.path(), "wf", &args, fragments);
    };
    waterfall(&["--settle", "-1", "--speeds", "1"], &["settle time [s] = -1", "0 ≤ value"]);
    waterfall(&["--speeds", "-60"], &["speed [rad/s] = -60", "-50 ≤ value ≤ 50"]);
    waterfall(&["--speeds", "0"], &["speed [rad/s] = 0", "not 0"]);
    // 1 s at 0.25 rad/s: the highest order (the ball pass, 0.15 Hz) lies below the 1 Hz resolution;
    // one period of it is the shortest record that resolves it.
    let ball_pass_hz = order_lines(&Parameters::default()).iter().map(|o| o.hz_per_rad_s * 0.25).fold(0.0, f64::max);
    let needed = format!("need record length ≥ {:.4} s", 1.0 / ball_pass_hz);
    waterfall(&["--speeds", "0.25,2", "--record", "1"], &["record length = 1 s", "DC bin", &needed]);

    // A settling time of 0 and a negative speed (turning the other way) run.
    let out = dir.path().join("ok");
    let (ok, _, said) = run(&[
        "waterfall",
        "--quiet",
        "--speeds=-1",
        "--settle",
        "0",
        "--record",
        "2",
        "--sample-rate",
        "256",
        "--out",
        &out.display().to_string(),
    ]);
    assert!(ok, "{said}");
}
