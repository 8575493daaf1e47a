//! Where the command's outputs go (src/io/mod.rs): what was at the output path before is never lost
//! unless it was the output's own earlier version. Each test makes one kind of target and runs the
//! command onto it the way a user would.

#![cfg(unix)]

use assert_cmd::Command;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::Path;

fn cmd() -> Command {
    Command::cargo_bin("shutter-fmu").unwrap()
}

/// A short constant-speed run: 11 rows.
const QUICK: [&str; 7] = ["simulate", "--profile", "constant", "--duration", "0.01", "--dt", "1e-3"];

fn simulate_into(out: &Path) -> std::process::Output {
    cmd().args(QUICK).arg("--out").arg(out).output().unwrap()
}

fn stderr(output: &std::process::Output) -> String {
    String::from_utf8_lossy(&output.stderr).to_string()
}

fn is_simulate_csv(text: &str) -> bool {
    text.starts_with("time,Fx,Fy,Fz,Mx,My,Mz,") && text.lines().count() == 12
}

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path).unwrap().permissions().mode() & 0o7777
}

#[test]
fn a_read_only_file_is_refused_and_left_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("F.csv");
    std::fs::write(&out, "kept\n").unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o444)).unwrap();
    let run = simulate_into(&out);
    assert!(!run.status.success(), "a read-only file was replaced");
    let said = stderr(&run);
    assert!(said.contains("F.csv") && said.contains("read-only") && said.lines().count() == 1, "{said}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "kept\n");
    assert_eq!(mode(&out), 0o444);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "a temporary file was left behind");
}

#[test]
fn a_replaced_file_keeps_its_permissions() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("F.csv");
    std::fs::write(&out, "old\n").unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o600)).unwrap();
    assert!(simulate_into(&out).status.success());
    assert!(is_simulate_csv(&std::fs::read_to_string(&out).unwrap()));
    assert_eq!(mode(&out), 0o600, "the private file became readable by others");
    // A new file is an ordinary one, readable by others.
    let new = dir.path().join("G.csv");
    assert!(simulate_into(&new).status.success());
    assert_eq!(mode(&new), 0o644);
}

#[test]
fn a_symbolic_link_is_written_through_to_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("data");
    std::fs::create_dir(&real).unwrap();
    let target = real.join("F.csv");
    std::fs::write(&target, "old\n").unwrap();
    let link = dir.path().join("latest.csv");
    // A relative link: resolved from the link's folder, not the working directory.
    std::os::unix::fs::symlink("data/F.csv", &link).unwrap();
    assert!(simulate_into(&link).status.success());
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced by a file");
    assert!(is_simulate_csv(&std::fs::read_to_string(&target).unwrap()), "the target was not written");
    assert_eq!(std::fs::read_dir(&real).unwrap().count(), 1, "a temporary file was left beside the target");

    // A dangling link: its target is created.
    let dangling = dir.path().join("next.csv");
    std::os::unix::fs::symlink(real.join("G.csv"), &dangling).unwrap();
    assert!(simulate_into(&dangling).status.success());
    assert!(std::fs::symlink_metadata(&dangling).unwrap().file_type().is_symlink());
    assert!(is_simulate_csv(&std::fs::read_to_string(real.join("G.csv")).unwrap()));

    // A link to a read-only file is refused like the file.
    std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o444)).unwrap();
    let run = simulate_into(&link);
    assert!(!run.status.success() && stderr(&run).contains("read-only"), "{}", stderr(&run));
}

#[test]
fn a_fifo_is_written_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let run = simulate_into(&fifo);
    assert!(run.status.success(), "{}", stderr(&run));
    // Checked before the join: a FIFO renamed over would leave the reader waiting for ever.
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "the FIFO was replaced by a file");
    assert!(is_simulate_csv(&reader.join().unwrap()), "the reader did not get the CSV");
}

#[test]
fn a_character_device_is_written_in_place() {
    // Root may replace anything in /dev, so a broken rule would destroy the machine's /dev/null:
    // root gets a null device of its own (major 1, minor 3) in a temporary folder instead.
    let dir = tempfile::tempdir().unwrap();
    let device = own_device(dir.path(), "c", "1", "3").unwrap_or_else(|| std::path::PathBuf::from("/dev/null"));
    let run = simulate_into(&device);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(std::fs::symlink_metadata(&device).unwrap().file_type().is_char_device(), "{} was replaced", device.display());
}

#[test]
fn a_dash_writes_the_data_to_stdout_and_the_report_to_stderr() {
    let run = simulate_into(Path::new("-"));
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(is_simulate_csv(&String::from_utf8_lossy(&run.stdout)), "stdout is not the CSV alone");
    assert!(stderr(&run).starts_with("simulated 0.01 s (11 samples)"), "{}", stderr(&run));
    assert!(!Path::new("-").exists(), "a file named '-' was written");
}

/// A node of the given kind ("c" or "b") and numbers in `dir`, made with mknod where the user may
/// (root); else None. Tests write to these rather than to /dev, which root could damage if a rule
/// were broken.
fn own_device(dir: &Path, kind: &str, major: &str, minor: &str) -> Option<std::path::PathBuf> {
    let node = dir.join(format!("{kind}-{major}-{minor}"));
    let made = std::process::Command::new("mknod").arg(&node).args([kind, major, minor]).stderr(std::process::Stdio::null()).status();
    made.is_ok_and(|s| s.success()).then_some(node)
}

#[test]
fn a_folder_or_a_block_device_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let run = simulate_into(dir.path());
    assert!(!run.status.success());
    assert!(stderr(&run).contains("is a folder"), "{}", stderr(&run));
    // Major 240 is for local use (Linux's devices.txt) and names no driver here, so even a broken
    // rule that wrote into it would reach nothing; without root, a system block device, which its
    // permissions protect.
    let block = own_device(dir.path(), "b", "240", "0").or_else(|| {
        ["/dev/loop0", "/dev/vda", "/dev/sda"]
            .iter()
            .map(std::path::PathBuf::from)
            .find(|p| std::fs::metadata(p).is_ok_and(|m| m.file_type().is_block_device()))
    });
    if let Some(block) = block {
        let run = simulate_into(&block);
        assert!(!run.status.success() && stderr(&run).contains("block device"), "{}", stderr(&run));
        assert!(std::fs::symlink_metadata(&block).unwrap().file_type().is_block_device(), "{} was replaced", block.display());
    }
}

#[test]
fn a_missing_output_folder_is_made_and_said() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new").join("deeper").join("F.csv");
    let run = simulate_into(&out);
    assert!(run.status.success());
    assert!(stderr(&run).contains(&format!("created folder {}", out.parent().unwrap().display())), "{}", stderr(&run));
    assert!(is_simulate_csv(&std::fs::read_to_string(&out).unwrap()));
}

#[test]
fn a_closed_pipe_ends_the_command_quietly() {
    // 2.5 MB of CSV into a reader that stops after 10 bytes: no panic, no error message.
    let cli = assert_cmd::cargo::cargo_bin("shutter-fmu");
    let script = format!("'{}' simulate --duration 1 --dt 1e-4 --out - | head -c 10 > /dev/null", cli.display());
    let run = std::process::Command::new("bash").arg("-c").arg(&script).output().unwrap();
    let said = stderr(&run);
    assert!(!said.contains("panicked") && !said.contains("Broken pipe"), "{said}");
    let script = format!("'{}' params | head -n 1 > /dev/null", cli.display());
    let run = std::process::Command::new("bash").arg("-c").arg(&script).output().unwrap();
    assert!(!stderr(&run).contains("panicked"), "{}", stderr(&run));
}

fn waterfall_into(out: &Path, extra: &[&str]) -> std::process::Output {
    cmd()
        .args(["waterfall", "--speeds", "1", "--settle", "0.2", "--record", "2", "--sample-rate", "512", "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn a_waterfall_rerun_removes_only_its_own_stale_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wf");
    // With speed ripple all six channels are drawn; without, Mx = −I_p ω̇ is zero.
    let first = waterfall_into(&out, &["--set", "drive.ripple_amplitude=0.01"]);
    assert!(first.status.success(), "{}", stderr(&first));
    assert!(out.join("waterfall_Mx.png").exists());
    std::fs::write(out.join("waterfall_notes.png"), "mine").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();

    let second = waterfall_into(&out, &[]);
    assert!(second.status.success(), "{}", stderr(&second));
    let said = String::from_utf8_lossy(&second.stdout);
    assert!(said.ends_with("removed the earlier run's waterfall_Mx.png\n"), "{said}");
    assert!(!out.join("waterfall_Mx.png").exists());
    for kept in ["waterfall_Fy.png", "waterfall_My.png", "orders.csv", "waterfall_notes.png", "notes.txt"] {
        assert!(out.join(kept).exists(), "{kept} is gone");
    }

    // Another format: the earlier run's pictures are not this run's.
    let third = waterfall_into(&out, &["--format", "svg"]);
    assert!(third.status.success());
    assert!(out.join("waterfall_Fy.svg").exists() && !out.join("waterfall_Fy.png").exists());
    assert!(out.join("waterfall_notes.png").exists());
}

#[test]
fn a_waterfall_onto_a_file_is_refused_before_it_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wf");
    std::fs::write(&out, "a file\n").unwrap();
    let run = waterfall_into(&out, &[]);
    assert!(!run.status.success());
    let said = stderr(&run);
    assert!(said.contains(&out.display().to_string()) && said.contains("is a file") && said.contains("folder"), "{said}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "a file\n");
}

#[test]
fn a_folder_output_onto_a_file_names_the_path_and_what_was_expected() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    std::fs::write(&out, "a file\n").unwrap();
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/tolerances.toml");
    let run = cmd().args(["sweep", "--plan-only", "--spec"]).arg(&spec).arg("--out").arg(&out).output().unwrap();
    assert!(!run.status.success());
    let said = stderr(&run);
    assert!(said.contains(&out.display().to_string()) && said.contains("is a file: expected a folder"), "{said}");
    assert!(!said.contains("os error 17"), "{said}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "a file\n");
}
