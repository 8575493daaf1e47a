//! `shutter-fmu package` refuses a library that is not one for its platform: not a shared library,
//! another format or machine, without the FMI functions, or (the host's) one that does not
//! instantiate the packaged model's GUID. The Windows libraries are small PE images built here, so
//! that these tests run without the cross toolchain.

use assert_cmd::Command;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn cmd() -> Command {
    Command::cargo_bin("shutter-fmu").unwrap()
}

/// The release build of a cdylib of the workspace, built once per test process. The whole
/// workspace, as scripts/build.sh builds it: a build of one package unifies the features of the
/// crates it shares otherwise and recompiles them (about 30 s a time on 2 cores).
fn built_library(target: &str) -> PathBuf {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR"));
    let built = fmi2_host::build_release(workspace, &[]).unwrap_or_else(|e| panic!("{e}"));
    fmi2_host::find_artifact(&built, target, "cdylib").unwrap_or_else(|e| panic!("{e}")).path.clone()
}

/// The product's library for this machine (the host's library of every FMU below).
fn models_library() -> &'static Path {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| built_library("fmu_models"))
}

/// This machine's FMI platform; None skips a test that needs one.
fn host_platform() -> Option<&'static str> {
    let platform = shutter_fmu::export::fmu::host_platform();
    if platform.is_none() {
        eprintln!("skipped: no FMI platform folder for this host");
    }
    platform
}

const I386: u16 = 0x014c;
const X86_64: u16 = 0x8664;

fn put_u16(bytes: &mut [u8], at: usize, value: u16) {
    bytes[at..at + 2].copy_from_slice(&value.to_le_bytes());
}

fn put_u32(bytes: &mut [u8], at: usize, value: u32) {
    bytes[at..at + 4].copy_from_slice(&value.to_le_bytes());
}

/// A PE image (PE32 for i386, PE32+ for x86-64) of one section that holds a few `ret` bytes and an
/// export table naming each of `exports` (Microsoft PE/COFF specification, §3, §6.3). `dll` sets
/// IMAGE_FILE_DLL; without it the image is an executable.
fn pe_image(machine: u16, dll: bool, exports: &[&str]) -> Vec<u8> {
    const FILE_ALIGNMENT: usize = 0x200;
    const SECTION_RVA: u32 = 0x1000;
    let pe32_plus = machine != I386;
    let optional_size: usize = if pe32_plus { 240 } else { 224 };
    let coff = 0x44; // after the 64-byte DOS header and the "PE\0\0" signature at e_lfanew = 0x40
    let optional = coff + 20;
    let section_header = optional + optional_size;
    let headers_size = FILE_ALIGNMENT;

    // The section: 16 bytes of `ret` (the functions' address), then the export directory.
    let mut names: Vec<&str> = exports.to_vec();
    names.sort(); // the name pointer table is sorted, for importers' binary search
    let count = names.len() as u32;
    let directory = 16u32;
    let functions = directory + 40;
    let name_pointers = functions + 4 * count;
    let ordinals = name_pointers + 4 * count;
    let mut strings = ordinals + 2 * count;
    let mut section = vec![0xc3u8; 16];
    section.resize(strings as usize, 0);
    let dll_name = strings;
    section.extend_from_slice(b"fixture.dll\0");
    strings += 12;
    put_u32(&mut section, directory as usize + 12, SECTION_RVA + dll_name);
    put_u32(&mut section, directory as usize + 16, 1); // ordinal base
    put_u32(&mut section, directory as usize + 20, count);
    put_u32(&mut section, directory as usize + 24, count);
    put_u32(&mut section, directory as usize + 28, SECTION_RVA + functions);
    put_u32(&mut section, directory as usize + 32, SECTION_RVA + name_pointers);
    put_u32(&mut section, directory as usize + 36, SECTION_RVA + ordinals);
    for (k, name) in names.iter().enumerate() {
        put_u32(&mut section, (functions + 4 * k as u32) as usize, SECTION_RVA);
        put_u32(&mut section, (name_pointers + 4 * k as u32) as usize, SECTION_RVA + strings);
        put_u16(&mut section, (ordinals + 2 * k as u32) as usize, k as u16);
        section.extend_from_slice(name.as_bytes());
        section.push(0);
        strings += name.len() as u32 + 1;
    }
    let virtual_size = section.len() as u32;
    let export_size = virtual_size - directory;
    section.resize(section.len().div_ceil(FILE_ALIGNMENT) * FILE_ALIGNMENT, 0);

    let mut image = vec![0u8; headers_size];
    image[0..2].copy_from_slice(b"MZ");
    put_u32(&mut image, 0x3c, 0x40);
    image[0x40..0x44].copy_from_slice(b"PE\0\0");
    put_u16(&mut image, coff, machine);
    put_u16(&mut image, coff + 2, 1); // one section
    put_u16(&mut image, coff + 16, optional_size as u16);
    let mut characteristics = 0x0002; // IMAGE_FILE_EXECUTABLE_IMAGE
    if dll {
        characteristics |= 0x2000; // IMAGE_FILE_DLL
    }
    if !pe32_plus {
        characteristics |= 0x0100; // IMAGE_FILE_32BIT_MACHINE
    }
    put_u16(&mut image, coff + 18, characteristics);
    put_u16(&mut image, optional, if pe32_plus { 0x20b } else { 0x10b });
    put_u32(&mut image, optional + 8, section.len() as u32); // SizeOfInitializedData
    put_u32(&mut image, optional + 20, SECTION_RVA); // BaseOfCode
    if pe32_plus {
        image[optional + 24..optional + 32].copy_from_slice(&0x1_8000_0000u64.to_le_bytes());
    } else {
        put_u32(&mut image, optional + 28, 0x1000_0000);
    }
    put_u32(&mut image, optional + 32, 0x1000); // SectionAlignment
    put_u32(&mut image, optional + 36, FILE_ALIGNMENT as u32);
    put_u16(&mut image, optional + 40, 6); // MajorOperatingSystemVersion
    put_u16(&mut image, optional + 48, 6); // MajorSubsystemVersion
    put_u32(&mut image, optional + 56, SECTION_RVA + virtual_size.div_ceil(0x1000) * 0x1000); // SizeOfImage
    put_u32(&mut image, optional + 60, headers_size as u32);
    put_u16(&mut image, optional + 68, 2); // IMAGE_SUBSYSTEM_WINDOWS_GUI
    let directories = optional + if pe32_plus { 112 } else { 96 };
    put_u32(&mut image, directories - 4, 16); // NumberOfRvaAndSizes
    put_u32(&mut image, directories, SECTION_RVA + directory); // the export table
    put_u32(&mut image, directories + 4, export_size);
    image[section_header..section_header + 8].copy_from_slice(b".edata\0\0");
    put_u32(&mut image, section_header + 8, virtual_size);
    put_u32(&mut image, section_header + 12, SECTION_RVA);
    put_u32(&mut image, section_header + 16, section.len() as u32);
    put_u32(&mut image, section_header + 20, headers_size as u32);
    put_u32(&mut image, section_header + 36, 0x6000_0020); // code, executable, readable
    image.extend_from_slice(&section);
    image
}

/// Every function FMI 2.0 (both interfaces) and FMI 3.0 name, as the product's DLL exports them.
fn fmi_functions() -> Vec<&'static str> {
    let standard = &fmi2_host::standard::CO_SIMULATION_FUNCTIONS;
    standard.iter().chain(&fmi2_host::standard::MODEL_EXCHANGE_FUNCTIONS).chain(&fmi2_host::standard::FMI3_FUNCTIONS).copied().collect()
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Runs `package` into `out` with `args`; returns its stderr, asserting that it failed on one line
/// and wrote no FMU.
fn refused(out: &Path, args: &[&std::ffi::OsStr]) -> String {
    let output = cmd().arg("package").arg("--host-only").arg("--out").arg(out).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!output.status.success(), "package accepted it: {}", String::from_utf8_lossy(&output.stdout));
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    let fmus: Vec<_> = std::fs::read_dir(out).map(|d| d.flatten().map(|e| e.file_name()).collect()).unwrap_or_default();
    assert!(fmus.is_empty(), "a refused library leaves no FMU: {fmus:?}");
    stderr
}

fn archive_entry(fmu: &Path, name: &str) -> Vec<u8> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let names: Vec<String> = zip.file_names().map(str::to_string).collect();
    let mut entry = zip.by_name(name).unwrap_or_else(|_| panic!("{name} is not in {}: {names:?}", fmu.display()));
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).unwrap();
    bytes
}

#[test]
fn a_text_file_is_not_packaged_as_the_host_library() {
    let Some(platform) = host_platform() else { return };
    let dir = tempfile::tempdir().unwrap();
    let notes = write(dir.path(), "notes.txt", b"release notes, not a library\n");
    let out = dir.path().join("fmu");
    let stderr = refused(&out, &["--binary".as_ref(), notes.as_os_str()]);
    let expected = format!("--binary {}: not a shared library for {platform} (found: unknown file format; expected ", notes.display());
    assert!(stderr.contains(&expected), "{stderr}");
}

/// The product's Windows DLL (here its likeness: a PE x86-64 DLL with every FMI export) given as the
/// Linux library.
#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
#[test]
fn a_windows_dll_is_not_the_linux_library() {
    let dir = tempfile::tempdir().unwrap();
    let dll = write(dir.path(), "fmu_models.dll", &pe_image(X86_64, true, &fmi_functions()));
    let stderr = refused(&dir.path().join("fmu"), &["--binary".as_ref(), dll.as_os_str()]);
    let expected = format!(
        "--binary {}: not a shared library for linux64 (found: a PE x86_64 DLL; expected an ELF x86_64 shared object)",
        dll.display()
    );
    assert!(stderr.contains(&expected), "{stderr}");
}

/// The test-only library of crates/fmu-faults exports every fmi2* function, but holds another model:
/// only instantiating the GUID tells it from the product's.
#[test]
fn the_fault_injection_library_does_not_instantiate_the_shutter_guid() {
    let Some(platform) = host_platform() else { return };
    let faults = built_library("fmu_faults");
    let dir = tempfile::tempdir().unwrap();
    let stderr = refused(&dir.path().join("fmu"), &["--binary".as_ref(), faults.as_os_str()]);
    let guid = shutter_fmi::shutter::model_info().guid();
    let expected = format!(
        "--binary {}: not a library of ShutterMicrovibration for {platform} (found: fmi2Instantiate returned NULL for its GUID {guid}",
        faults.display()
    );
    assert!(stderr.contains(&expected), "{stderr}");
    assert!(stderr.contains("ShutterFaultInjection"), "the library's own reason is quoted: {stderr}");
}

#[test]
fn a_win32_dll_lands_in_the_win32_folder_and_fmi3s_x86_windows() {
    if host_platform().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let dll_bytes = pe_image(I386, true, &fmi_functions());
    let dll = write(dir.path(), "fmu_models_win32.dll", &dll_bytes);
    let out = dir.path().join("fmu");
    let mut added = std::ffi::OsString::from("win32=");
    added.push(&dll);
    let output = cmd()
        .args(["package", "--host-only", "--fmi", "2,3", "--binary"])
        .arg(models_library())
        .arg("--add-binary")
        .arg(&added)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert_eq!(archive_entry(&out.join("ShutterMicrovibration.fmu"), "binaries/win32/ShutterMicrovibration.dll"), dll_bytes);
    assert_eq!(archive_entry(&out.join("ShutterMicrovibration-fmi3.fmu"), "binaries/x86-windows/ShutterMicrovibration.dll"), dll_bytes);
}

#[test]
fn a_32_bit_dll_is_not_a_win64_library() {
    if host_platform().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let dll = write(dir.path(), "fmu_models.dll", &pe_image(I386, true, &fmi_functions()));
    let spec = format!("win64={}", dll.display());
    let stderr =
        refused(&dir.path().join("fmu"), &["--binary".as_ref(), models_library().as_os_str(), "--add-binary".as_ref(), spec.as_ref()]);
    let expected = format!("--add-binary {spec}: not a shared library for win64 (found: a PE i386 DLL; expected a PE x86_64 DLL)");
    assert!(stderr.contains(&expected), "{stderr}");
}

#[test]
fn a_windows_executable_or_a_dll_without_the_fmi_functions_is_refused() {
    if host_platform().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let exe = write(dir.path(), "fmu_models.exe", &pe_image(X86_64, false, &fmi_functions()));
    let spec = format!("win64={}", exe.display());
    let stderr =
        refused(&dir.path().join("fmu"), &["--binary".as_ref(), models_library().as_os_str(), "--add-binary".as_ref(), spec.as_ref()]);
    assert!(stderr.contains(&format!("--add-binary {spec}: not a shared library for win64 (found: a PE x86_64 executable;")), "{stderr}");

    let mut some: Vec<&str> = fmi_functions();
    some.retain(|f| *f != "fmi2DoStep" && *f != "fmi2Instantiate");
    let dll = write(dir.path(), "partial.dll", &pe_image(X86_64, true, &some));
    let spec = format!("win64={}", dll.display());
    let stderr =
        refused(&dir.path().join("fmu"), &["--binary".as_ref(), models_library().as_os_str(), "--add-binary".as_ref(), spec.as_ref()]);
    let expected =
        format!("--add-binary {spec}: not an FMI 2.0 library for win64 (found: a PE x86_64 DLL without fmi2Instantiate, fmi2DoStep;");
    assert!(stderr.contains(&expected), "{stderr}");

    // The shutter declares Model Exchange: a Co-Simulation-only binary cannot run it.
    let co_simulation_only: Vec<&str> =
        fmi_functions().into_iter().filter(|f| !fmi2_host::standard::MODEL_EXCHANGE_FUNCTIONS.contains(f)).collect();
    let dll = write(dir.path(), "co_simulation.dll", &pe_image(X86_64, true, &co_simulation_only));
    let spec = format!("win64={}", dll.display());
    let stderr =
        refused(&dir.path().join("fmu"), &["--binary".as_ref(), models_library().as_os_str(), "--add-binary".as_ref(), spec.as_ref()]);
    let lacking = fmi2_host::standard::MODEL_EXCHANGE_FUNCTIONS.join(", ");
    assert!(
        stderr.contains(&format!("--add-binary {spec}: not an FMI 2.0 library for win64 (found: a PE x86_64 DLL without {lacking};")),
        "{stderr}"
    );
}

#[test]
fn a_platform_fmi_does_not_name_is_refused_with_the_allowed_ones() {
    let dir = tempfile::tempdir().unwrap();
    let stderr = refused(&dir.path().join("fmu"), &["--add-binary".as_ref(), "win16=fmu_models.dll".as_ref()]);
    assert!(
        stderr.contains("--add-binary win16=fmu_models.dll: platform 'win16' is not an FMI platform: allowed win32, win64, linux32, linux64, aarch64-linux, darwin32, darwin64"),
        "{stderr}"
    );
}

#[test]
fn this_machines_library_is_neither_an_aarch64_linux_nor_a_mac_library() {
    // The machine names the refusal: an x86_64 ELF library given for aarch64 Linux, and for the
    // Macs, whose darwin64 takes either machine's Mach-O library, or both in one universal file.
    if host_platform() != Some("linux64") {
        eprintln!("skipped: needs a linux64 host library");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (platform, expected) in
        [("aarch64-linux", "an ELF aarch64 shared object"), ("darwin64", "a Mach-O x86_64 or aarch64 dynamic library")]
    {
        let spec = format!("{platform}={}", models_library().display());
        let stderr = refused(&dir.path().join("fmu"), &["--add-binary".as_ref(), spec.as_ref()]);
        let message =
            format!("--add-binary {spec}: not a shared library for {platform} (found: an ELF x86_64 shared object; expected {expected})");
        assert!(stderr.contains(&message), "{stderr}");
    }
}
