//! Packaging: the shared library and the generated `modelDescription.xml`, documentation and static
//! template files zipped into a `.fmu` (FMI 2.0 §2.3, FMI 3.0 §2.5 layout). The one library exports
//! both versions' functions, so an FMI 3.0 FMU differs from its FMI 2.0 twin only in its
//! description, its platform folders and its file name. The archive is deterministic: sorted
//! entries, fixed timestamps and permissions, so the same inputs give the same bytes.

use super::library::machine_parts;
use crate::error::{Error, Result};
use crate::io::{write_atomically, FileError};
use fmi_slave::{Causality, ModelInfo, VariableType};
use quick_xml::escape::escape;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Static files every FMU carries (from `fmu-template/`), as (path in the archive, bytes).
const TEMPLATE_FILES: &[(&str, &[u8])] = &[("documentation/style.css", include_bytes!("../../fmu-template/documentation/style.css"))];

/// An FMI platform: its FMI 2.0 folder (the name `--add-binary` takes), the machines its library
/// is built for with each one's FMI 3.0 folder, and what a shared library for it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Platform {
    pub name: &'static str,
    pub extension: &'static str,
    pub format: object::BinaryFormat,
    /// FMI 3.0 names architecture-system tuples, one machine each (FMI 3.0 §2.5.1.4). FMI 2.0's
    /// darwin64 holds both of a Mac's machines: one universal library, as fmpy loads darwin64 on
    /// Intel and on Apple silicon alike.
    pub machines: &'static [(object::Architecture, &'static str)],
}

/// The platforms of FMI 2.0 (§2.3: win32, win64, linux32, linux64, darwin32, darwin64), and
/// aarch64 Linux: for a platform outside those six, FMI 2.0.4 §2.3 names the folder by FMI 3.0's
/// tuple.
pub const PLATFORMS: &[Platform] = {
    use object::{Architecture::*, BinaryFormat::*};
    &[
        Platform { name: "win32", extension: "dll", format: Pe, machines: &[(I386, "x86-windows")] },
        Platform { name: "win64", extension: "dll", format: Pe, machines: &[(X86_64, "x86_64-windows")] },
        Platform { name: "linux32", extension: "so", format: Elf, machines: &[(I386, "x86-linux")] },
        Platform { name: "linux64", extension: "so", format: Elf, machines: &[(X86_64, "x86_64-linux")] },
        Platform { name: "aarch64-linux", extension: "so", format: Elf, machines: &[(Aarch64, "aarch64-linux")] },
        Platform { name: "darwin32", extension: "dylib", format: MachO, machines: &[(I386, "x86-darwin")] },
        Platform {
            name: "darwin64",
            extension: "dylib",
            format: MachO,
            machines: &[(X86_64, "x86_64-darwin"), (Aarch64, "aarch64-darwin")],
        },
    ]
};

impl Platform {
    /// Whether a library of this platform may be built for `machine`.
    pub fn accepts(&self, machine: object::Architecture) -> bool {
        self.machines.iter().any(|(m, _)| *m == machine)
    }
}

/// The FMI platform of a folder name, or why it is none.
pub fn fmi_platform(name: &str) -> Result<&'static Platform> {
    PLATFORMS.iter().find(|p| p.name == name).ok_or_else(|| {
        let known: Vec<&str> = PLATFORMS.iter().map(|p| p.name).collect();
        Error::Input(format!("platform '{name}' is not an FMI platform: allowed {}", known.join(", ")))
    })
}

/// The FMI version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    V2,
    V3,
}

impl FmiVersion {
    /// `--fmi 2` or `--fmi 3`.
    pub fn parse(text: &str) -> Result<Self> {
        match text.trim() {
            "2" | "2.0" => Ok(Self::V2),
            "3" | "3.0" => Ok(Self::V3),
            other => Err(Error::Input(format!("--fmi {other}: allowed 2, 3 or both (2,3)"))),
        }
    }

    pub fn model_description(self, info: &ModelInfo) -> String {
        match self {
            Self::V2 => info.model_description_xml(),
            Self::V3 => info.model_description_xml_fmi3(),
        }
    }

    /// The FMU's file name: FMI 3.0 FMUs carry the version so that both sit side by side.
    pub fn file_name(self, info: &ModelInfo) -> String {
        match self {
            Self::V2 => format!("{}.fmu", info.model_identifier),
            Self::V3 => format!("{}-fmi3.fmu", info.model_identifier),
        }
    }

    /// The binaries a library of `platform` becomes in an FMU of this version, as (folder, bytes):
    /// FMI 2.0 carries the file whole in the platform's folder; FMI 3.0 gives each machine the
    /// library holds a folder of its own, so a universal Mach-O goes in as its thin parts.
    pub fn binaries<'a>(self, platform: &Platform, library: &'a [u8]) -> Result<Vec<(&'static str, &'a [u8])>> {
        if self == Self::V2 {
            return Ok(vec![(platform.name, library)]);
        }
        let parts = machine_parts(library).map_err(|e| Error::Input(format!("a {} library that does not read: {e}", platform.name)))?;
        let binaries: Vec<(&'static str, &[u8])> = platform
            .machines
            .iter()
            .filter_map(|(machine, folder)| parts.iter().find(|(m, _)| m == machine).map(|(_, bytes)| (*folder, *bytes)))
            .collect();
        if binaries.is_empty() {
            return Err(Error::Input(format!("a {} library for none of its machines", platform.name)));
        }
        Ok(binaries)
    }
}

/// The FMI platform folder of this machine.
pub fn host_platform() -> Option<&'static str> {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => Some("linux64"),
        ("linux", "aarch64") => Some("aarch64-linux"),
        ("windows", "x86_64") => Some("win64"),
        ("macos", "x86_64") | ("macos", "aarch64") => Some("darwin64"),
        _ => None,
    }
}

/// File name of the host's shared library built by `cargo build -p fmu-binary`.
pub fn host_library_file_name() -> String {
    format!("{}fmu_models{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX)
}

/// The built library next to the running executable (both land in `target/<profile>/`).
pub fn default_library_path() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    Some(exe.parent()?.join(host_library_file_name()))
}

/// Cross builds `package` takes beside the host's library: (target folder, FMI platform folder),
/// the first of a platform that exists winning. `scripts/cross.sh` makes the gnu Windows build, the
/// aarch64 Linux one and the universal macOS one (cargo-zigbuild's `universal2-apple-darwin`
/// folder); the others are what a cross build elsewhere would give.
pub const CROSS_TARGETS: &[(&str, &str)] = &[
    ("x86_64-pc-windows-gnu", "win64"),
    ("x86_64-pc-windows-msvc", "win64"),
    ("x86_64-unknown-linux-gnu", "linux64"),
    ("aarch64-unknown-linux-gnu", "aarch64-linux"),
    ("universal2-apple-darwin", "darwin64"),
    ("aarch64-apple-darwin", "darwin64"),
    ("x86_64-apple-darwin", "darwin64"),
];

fn library_file_name(platform: &str) -> &'static str {
    match platform {
        "win64" => "fmu_models.dll",
        "darwin64" => "libfmu_models.dylib",
        _ => "libfmu_models.so",
    }
}

/// The libraries cross-built into the same target folder as `host_library` (`target/<profile>/…`
/// → `target/<triple>/<profile>/…`), one per platform, except the host's own: (platform, path).
pub fn cross_built_libraries(host_library: &Path) -> Vec<(String, PathBuf)> {
    let (Some(profile_dir), Some(host)) = (host_library.parent(), host_platform()) else { return Vec::new() };
    let (Some(profile), Some(target_dir)) = (profile_dir.file_name(), profile_dir.parent()) else { return Vec::new() };
    let mut found: Vec<(String, PathBuf)> = Vec::new();
    for (triple, platform) in CROSS_TARGETS {
        let path = target_dir.join(triple).join(profile).join(library_file_name(platform));
        if *platform != host && path.is_file() && !found.iter().any(|(p, _)| p == platform) {
            found.push((platform.to_string(), path));
        }
    }
    found
}

/// Builds the `.fmu` archive in memory: `binaries` are (FMI 2.0 platform, library path) pairs.
/// Returns its bytes and the platform folders it carries, in the order of `binaries`.
pub fn fmu_archive(
    info: &ModelInfo,
    version: FmiVersion,
    binaries: &[(String, PathBuf)],
    contents: FmuContents,
) -> Result<(Vec<u8>, Vec<&'static str>)> {
    if binaries.is_empty() {
        return Err(Error::Input("no binary to package".into()));
    }
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), version.model_description(info).into_bytes()),
        ("documentation/index.html".into(), documentation_html(info, version, contents.about_html).into_bytes()),
    ];
    entries.extend(TEMPLATE_FILES.iter().map(|(p, b)| (p.to_string(), b.to_vec())));
    entries.extend(contents.resources.iter().map(|(name, bytes)| (format!("resources/{name}"), bytes.clone())));
    let mut folders = Vec::new();
    for (platform, path) in binaries {
        let platform = fmi_platform(platform)?;
        let bytes = std::fs::read(path).map_err(|e| FileError::new(path, e))?;
        for (folder, binary) in version.binaries(platform, &bytes)? {
            let name = format!("binaries/{folder}/{}.{}", info.model_identifier, platform.extension);
            if entries.iter().any(|(n, _)| *n == name) {
                return Err(Error::Input(format!("two binaries given for platform {}", platform.name)));
            }
            entries.push((name, binary.to_vec()));
            folders.push(folder);
        }
    }
    Ok((deterministic_zip(entries.iter().map(|(n, b)| (n.clone(), b.as_slice())).collect())?, folders))
}

/// A zip whose bytes depend only on its entries: sorted names, fixed timestamps and permissions.
/// An entry that is itself a zip (an SSP's FMUs) is stored as it is: deflating it again gains
/// nothing and took most of the time `package --chain` spent (measured: 1.9 s with five binaries).
pub fn deterministic_zip(mut entries: Vec<(String, &[u8])>) -> Result<Vec<u8>> {
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let deflated = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let stored = deflated.compression_method(zip::CompressionMethod::Stored);
    let zip_error = |e: zip::result::ZipError| Error::Input(format!("writing the archive: {e}"));
    for (name, bytes) in entries {
        let options = if name.ends_with(".fmu") { stored } else { deflated };
        zip.start_file(name.as_str(), options).map_err(zip_error)?;
        zip.write_all(bytes).map_err(|e| Error::Input(format!("writing the archive: {e}")))?;
    }
    Ok(zip.finish().map_err(zip_error)?.into_inner())
}

/// A `.fmu` written to disk, and its bytes (a system archive carries them again).
pub struct WrittenFmu {
    pub path: PathBuf,
    /// `<modelIdentifier>.fmu` or `<modelIdentifier>-fmi3.fmu`.
    pub file_name: String,
    pub archive: Vec<u8>,
    /// The folders under `binaries/`.
    pub platform_folders: Vec<&'static str>,
}

/// Writes `<out_dir>/<modelIdentifier>.fmu` (FMI 2.0) or `<modelIdentifier>-fmi3.fmu` atomically.
pub fn write_fmu(
    info: &ModelInfo,
    version: FmiVersion,
    binaries: &[(String, PathBuf)],
    contents: FmuContents,
    out_dir: &Path,
) -> Result<WrittenFmu> {
    let (archive, platform_folders) = fmu_archive(info, version, binaries, contents)?;
    let file_name = version.file_name(info);
    let path = out_dir.join(&file_name);
    write_atomically(&path, &archive)?;
    Ok(WrittenFmu { path, file_name, archive, platform_folders })
}

fn format_real(v: Option<f64>) -> String {
    v.map(|v| format!("{v}")).unwrap_or_default()
}

/// Markdown table of the variables (the book and the FMU's documentation share the same rows).
pub fn variable_table_markdown(info: &ModelInfo) -> String {
    let mut s =
        String::from("| name | vr | causality | type | unit | start | min | max | description |\n|---|---|---|---|---|---|---|---|---|\n");
    for v in &info.variables {
        let (kind, unit, start, min, max) = type_columns(&v.var_type);
        s += &format!(
            "| `{}` | {} | {:?} | {kind} | {unit} | {start} | {min} | {max} | {} |\n",
            v.name,
            v.value_reference,
            v.causality,
            v.description.replace('|', "\\|")
        );
    }
    s
}

fn type_columns(t: &VariableType) -> (&'static str, String, String, String, String) {
    match t {
        VariableType::Real { unit, min, max, start, .. } => {
            ("Real", unit.clone().unwrap_or_default(), format_real(*start), format_real(*min), format_real(*max))
        }
        VariableType::Integer { min, max, start, .. } => (
            "Integer",
            String::new(),
            start.map(|v| v.to_string()).unwrap_or_default(),
            min.map(|v| v.to_string()).unwrap_or_default(),
            max.map(|v| v.to_string()).unwrap_or_default(),
        ),
        VariableType::Boolean { start } => {
            ("Boolean", String::new(), start.map(|v| v.to_string()).unwrap_or_default(), String::new(), String::new())
        }
    }
}

/// What an FMU carries besides its interface and binaries: the model's own section of
/// `documentation/index.html` (HTML, from the model's adapter) and files for `resources/`.
#[derive(Debug, Clone, Copy, Default)]
pub struct FmuContents<'a> {
    pub about_html: &'a str,
    /// (name in resources/, bytes).
    pub resources: &'a [(String, Vec<u8>)],
}

/// `documentation/index.html`: what the model is (`about_html`, the model's own words), its
/// variables with units, defaults and ranges.
pub fn documentation_html(info: &ModelInfo, version: FmiVersion, about_html: &str) -> String {
    let (fmi, token) = if version == FmiVersion::V2 { ("FMI 2.0", "GUID") } else { ("FMI 3.0", "instantiation token") };
    let mut rows = String::new();
    for group in [Causality::Input, Causality::Output, Causality::Parameter, Causality::CalculatedParameter] {
        for v in info.variables.iter().filter(|v| v.causality == group) {
            let (kind, unit, start, min, max) = type_columns(&v.var_type);
            rows += &format!(
                "<tr><td><code>{}</code></td><td>{}</td><td>{:?}</td><td>{kind}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                escape(&v.name),
                v.value_reference,
                v.causality,
                escape(&unit),
                escape(&start),
                escape(&min),
                escape(&max),
                escape(&v.description)
            );
        }
    }
    let experiment = info
        .default_experiment
        .map(|d| format!("start {} s, stop {} s, step {} s", d.start_time, d.stop_time, d.step_size))
        .unwrap_or_else(|| "none".into());
    format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head><meta charset="utf-8"><title>{name}</title><link rel="stylesheet" href="style.css"></head>
<body>
<h1>{name} {version}</h1>
<p>{description}.</p>
<p>{fmi} Co-Simulation, {token} <code>{guid}</code>, generated by {tool}. Default experiment: {experiment}.</p>
{about}<h2>Variables</h2>
<table>
<thead><tr><th>name</th><th>vr</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>min</th><th>max</th><th>description</th></tr></thead>
<tbody>
{rows}</tbody>
</table>
</body>
</html>
"#,
        name = escape(&info.model_name),
        version = escape(&info.version),
        description = escape(&info.description),
        guid = escape(info.guid()),
        tool = escape(&info.generation_tool),
        about = about_html,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_fmi2_platform_has_its_fmi3_folders_and_library_extension() {
        use object::Architecture::*;
        let expected = [
            ("win32", vec![(I386, "x86-windows")], "dll"),
            ("win64", vec![(X86_64, "x86_64-windows")], "dll"),
            ("linux32", vec![(I386, "x86-linux")], "so"),
            ("linux64", vec![(X86_64, "x86_64-linux")], "so"),
            ("aarch64-linux", vec![(Aarch64, "aarch64-linux")], "so"),
            ("darwin32", vec![(I386, "x86-darwin")], "dylib"),
            ("darwin64", vec![(X86_64, "x86_64-darwin"), (Aarch64, "aarch64-darwin")], "dylib"),
        ];
        for (name, machines, extension) in &expected {
            let platform = fmi_platform(name).unwrap();
            assert_eq!(platform.extension, *extension, "{name}");
            assert_eq!(platform.machines, machines.as_slice(), "{name}");
        }
        assert_eq!(PLATFORMS.len(), expected.len());
        let refused = fmi_platform("x86_64-linux").unwrap_err().to_string();
        assert_eq!(
            refused,
            "platform 'x86_64-linux' is not an FMI platform: allowed win32, win64, linux32, linux64, aarch64-linux, darwin32, darwin64"
        );
    }

    #[test]
    fn cross_builds_are_found_beside_the_host_library_in_the_same_profile() {
        let target = tempfile::tempdir().unwrap();
        let touch = |relative: &str| {
            let path = target.path().join(relative);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, b"").unwrap();
            path
        };
        let host = touch("release/libfmu_models.so");
        let gnu = touch("x86_64-pc-windows-gnu/release/fmu_models.dll");
        touch("x86_64-pc-windows-msvc/release/fmu_models.dll"); // the same platform: the first one wins
        let debug = touch("x86_64-pc-windows-gnu/debug/fmu_models.dll"); // another profile
        touch("x86_64-unknown-linux-gnu/release/libfmu_models.so"); // the host's platform
        let arm = touch("aarch64-unknown-linux-gnu/release/libfmu_models.so");
        touch("aarch64-apple-darwin/release/libfmu_models.dylib"); // one half of the universal one below
        let universal = touch("universal2-apple-darwin/release/libfmu_models.dylib");
        assert_eq!(
            cross_built_libraries(&host),
            vec![("win64".to_string(), gnu), ("aarch64-linux".to_string(), arm), ("darwin64".to_string(), universal)]
        );
        assert_eq!(cross_built_libraries(&target.path().join("debug/libfmu_models.so")), vec![("win64".to_string(), debug)]);
        assert!(cross_built_libraries(&target.path().join("bench/libfmu_models.so")).is_empty());
    }

    fn u16_at(bytes: &[u8], at: usize) -> u16 {
        u16::from_le_bytes([bytes[at], bytes[at + 1]])
    }

    fn u32_at(bytes: &[u8], at: usize) -> u32 {
        u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
    }

    /// Read from the archive's own headers (APPNOTE 4.3.7, 4.3.12, 4.3.16), not through a zip reader.
    #[test]
    fn the_zip_sorts_its_entries_and_fixes_every_time_stamp_and_permission() {
        let entries =
            vec![("b/z.txt".to_string(), &b"zz"[..]), ("a.xml".to_string(), &b"<a/>"[..]), ("b/a.bin".to_string(), &[0u8, 1, 2][..])];
        let bytes = deterministic_zip(entries).unwrap();
        let end = bytes.len() - 22; // the end-of-central-directory record, no archive comment
        assert_eq!(u32_at(&bytes, end), 0x0605_4b50);
        let count = u16_at(&bytes, end + 10) as usize;
        let mut at = u32_at(&bytes, end + 16) as usize;
        let mut names = Vec::new();
        for _ in 0..count {
            assert_eq!(u32_at(&bytes, at), 0x0201_4b50, "a central directory header");
            let name_len = u16_at(&bytes, at + 28) as usize;
            let name = String::from_utf8(bytes[at + 46..at + 46 + name_len].to_vec()).unwrap();
            // DOS time 00:00:00, date 1980-01-01: (0 << 9) | (1 << 5) | 1.
            assert_eq!((u16_at(&bytes, at + 12), u16_at(&bytes, at + 14)), (0, 0x21), "{name}: central time stamp");
            assert_eq!(u16_at(&bytes, at + 4) >> 8, 3, "{name}: made by a Unix system, so the mode below counts");
            assert_eq!(u32_at(&bytes, at + 38) >> 16, 0o100_644, "{name}: a regular file, rw-r--r--");
            let local = u32_at(&bytes, at + 42) as usize;
            assert_eq!(u32_at(&bytes, local), 0x0403_4b50, "{name}: its local header");
            assert_eq!((u16_at(&bytes, local + 10), u16_at(&bytes, local + 12)), (0, 0x21), "{name}: local time stamp");
            names.push(name);
            at += 46 + name_len + u16_at(&bytes, at + 30) as usize + u16_at(&bytes, at + 32) as usize;
        }
        assert_eq!(names, ["a.xml", "b/a.bin", "b/z.txt"]);
        // Whatever order the entries come in.
        let shuffled =
            vec![("b/a.bin".to_string(), &[0u8, 1, 2][..]), ("b/z.txt".to_string(), &b"zz"[..]), ("a.xml".to_string(), &b"<a/>"[..])];
        assert_eq!(deterministic_zip(shuffled).unwrap(), bytes);
    }

    /// APPNOTE 4.4.5: compression method 8 is deflate, 0 is stored.
    #[test]
    fn a_zip_inside_the_zip_is_stored_and_everything_else_deflated() {
        let inner = deterministic_zip(vec![("a.xml".to_string(), &b"<a/>"[..])]).unwrap();
        let bytes = deterministic_zip(vec![("resources/m.fmu".to_string(), &inner[..]), ("s.ssd".to_string(), &b"<s/>"[..])]).unwrap();
        let end = bytes.len() - 22;
        let mut at = u32_at(&bytes, end + 16) as usize;
        let mut methods = Vec::new();
        for _ in 0..u16_at(&bytes, end + 10) {
            let name_len = u16_at(&bytes, at + 28) as usize;
            methods.push((String::from_utf8(bytes[at + 46..at + 46 + name_len].to_vec()).unwrap(), u16_at(&bytes, at + 10)));
            at += 46 + name_len + u16_at(&bytes, at + 30) as usize + u16_at(&bytes, at + 32) as usize;
        }
        assert_eq!(methods, [("resources/m.fmu".to_string(), 0), ("s.ssd".to_string(), 8)]);
        let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
        let mut copy = Vec::new();
        std::io::Read::read_to_end(&mut archive.by_name("resources/m.fmu").unwrap(), &mut copy).unwrap();
        assert_eq!(copy, inner, "the stored FMU reads back byte for byte");
    }
}
