//! Packaging FMI 2.0 Co-Simulation units: build the cdylibs, write `modelDescription.xml` and
//! `documentation/index.html` from the model's table, check the binary's exported symbols, zip.
//!
//! Generic over the model: the inputs are [`FmuSpec`]s (`ModelInfo` + variable table + path of the
//! built shared library), so this module knows nothing about the plant or the controller. The
//! intended wiring (once the FMU crates exist, as `crate-type = ["cdylib", "rlib"]` dependencies
//! of xtask exposing their `ModelInfo` and table):
//!
//! ```ignore
//! build_cdylibs(&["fmu-plant", "fmu-controller"])?;
//! let dir = target_dir().join("release");
//! let specs = [
//!     FmuSpec::new(&fmu_plant::Plant::INFO, fmu_plant::Plant::VARIABLES, cdylib_path(&dir, "fmu-plant")),
//!     FmuSpec::new(&fmu_controller::Controller::INFO, fmu_controller::Controller::VARIABLES,
//!                  cdylib_path(&dir, "fmu-controller")),
//! ];
//! for s in &specs { write_fmu(s, &target_dir().join("fmu"))?; }
//! ```
//!
//! Archive layout (FMI 2.0 section 2.3): `modelDescription.xml`, `binaries/linux64/<id>.so`,
//! `documentation/index.html`. FMI 3.0 archives (`<id>-fmi3.fmu`, so that users cannot mix
//! them up with the FMI 2 `<id>.fmu`) hold the same binary under `binaries/x86_64-linux/` and the
//! FMI 3 XML (`<id>-describe --fmi3`). The FMU crates export both `fmi2*` and `fmi3*` from one
//! cdylib, so one build serves both archives.
//! entry names are relative, `/`-separated, never `./`-prefixed.
//! Entries are deflated with a fixed timestamp (1980-01-01) in a fixed order, so the same inputs
//! give a byte-identical `.fmu`.

use std::fs;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use fmi_glue::xml::{documentation_html, model_description_fmi2};
use fmi_glue::{ModelInfo, Variable};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipArchive, ZipWriter};

/// FMI 2.0 platform folder of the binary.
pub const PLATFORM_DIR: &str = "binaries/linux64";
/// FMI 3.0 platform tuple folder of the binary.
pub const PLATFORM_DIR_FMI3: &str = "binaries/x86_64-linux";

/// Which FMI version an archive is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0: `<id>.fmu`, `binaries/linux64`.
    Fmi2,
    /// FMI 3.0: `<id>-fmi3.fmu`, `binaries/x86_64-linux`.
    Fmi3,
}

impl FmiVersion {
    /// Folder of the shared library inside the archive.
    pub fn platform_dir(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => PLATFORM_DIR,
            FmiVersion::Fmi3 => PLATFORM_DIR_FMI3,
        }
    }
    /// Archive file name for a model identifier. The FMI 3 file carries a `-fmi3` suffix so the
    /// two cannot be mixed up (the model identifier, and so the `.so` name, stays the same).
    pub fn file_name(self, id: &str) -> String {
        match self {
            FmiVersion::Fmi2 => format!("{id}.fmu"),
            FmiVersion::Fmi3 => format!("{id}-fmi3.fmu"),
        }
    }
    /// The functions the binary must export.
    pub fn functions(self) -> &'static [&'static str] {
        match self {
            FmiVersion::Fmi2 => fmi_glue::fmi2::EXPORTED_FUNCTIONS,
            FmiVersion::Fmi3 => fmi_glue::fmi3::EXPORTED_FUNCTIONS,
        }
    }
}

/// What goes into one `.fmu`.
#[derive(Clone, Debug)]
pub struct FmuSpec<'a> {
    /// Model-level facts (identifier, flags, ...).
    pub info: &'a ModelInfo,
    /// The variable table.
    pub variables: &'a [Variable],
    /// The built shared library (any file name; it is stored as `<modelIdentifier>.so`).
    pub shared_library: PathBuf,
    /// Check that the library exports every FMI 2.0 function (on for real builds).
    pub check_symbols: bool,
}

impl<'a> FmuSpec<'a> {
    /// A spec with the symbol check on.
    pub fn new(info: &'a ModelInfo, variables: &'a [Variable], shared_library: PathBuf) -> Self {
        FmuSpec {
            info,
            variables,
            shared_library,
            check_symbols: true,
        }
    }
}

/// The workspace root (parent of this crate's manifest directory).
pub fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(Path::to_path_buf).unwrap_or(manifest)
}

/// Cargo's target directory (`CARGO_TARGET_DIR` or `<root>/target`).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"))
}

/// Path of the cdylib cargo builds for `package` in `profile_dir` (e.g. `target/release`):
/// `lib<package with - as _>.so`.
pub fn cdylib_path(profile_dir: &Path, package: &str) -> PathBuf {
    profile_dir.join(format!("lib{}.so", package.replace('-', "_")))
}

/// Which build of the shared libraries goes into the archives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Build {
    /// Linked by zig (cargo-zigbuild) against the glibc 2.17 symbol set, symbols stripped,
    /// generic x86-64: what we ship (`cargo xtask fmu`).
    Baseline,
    /// Plain `cargo build --release` against this machine's glibc (`cargo xtask fmu --host`):
    /// for development on this machine only.
    Host,
}

/// cargo-zigbuild's target for the baseline: the host triple with the glibc version to link
/// against.
pub const BASELINE_TARGET: &str = "x86_64-unknown-linux-gnu.2.17";
/// The oldest glibc the shipped binaries load on (manylinux2014's baseline).
pub const BASELINE_GLIBC: [u32; 3] = [2, 17, 0];

impl Build {
    /// Where cargo puts this build's artifacts: the baseline is a `--target` build, so it has its
    /// own directory and never invalidates the host build the tests and tools use.
    pub fn profile_dir(self) -> PathBuf {
        match self {
            Build::Baseline => target_dir().join("x86_64-unknown-linux-gnu/release"),
            Build::Host => target_dir().join("release"),
        }
    }
}

/// `cargo build --release -p <each package>` (the cdylibs, host build).
pub fn build_cdylibs(packages: &[&str]) -> Result<(), String> {
    let mut args = vec!["build", "--release"];
    for p in packages {
        args.extend(["-p", p]);
    }
    cargo(&args)
}

/// `cargo zigbuild --release --target x86_64-unknown-linux-gnu.2.17 -p <each package>`, with
/// cargo-zigbuild and zig from the venv whose interpreter is `python`. The flags are fixed here
/// rather than taken from the environment: `RUSTFLAGS`/config flags (e.g.
/// `-C target-cpu=native`) would make the shipped code depend on the build machine, so they
/// are cleared; `strip = "symbols"` drops the static symbol table (the dynamic one, with the
/// FMI functions, stays; panic messages carry file and line without it).
pub fn build_cdylibs_baseline(packages: &[&str], python: &Path) -> Result<(), String> {
    let bin = python.parent().ok_or("venv interpreter has no directory")?;
    let zigbuild = bin.join("cargo-zigbuild");
    let mut args = vec!["zigbuild", "--release", "--target", BASELINE_TARGET];
    for p in packages {
        args.extend(["-p", p]);
    }
    println!("$ {} {}", zigbuild.display(), args.join(" "));
    let status = Command::new(&zigbuild)
        .current_dir(workspace_root())
        .args(&args)
        // cargo-zigbuild runs zig as `<python> -m ziglang` (the ziglang wheel).
        .env("CARGO_ZIGBUILD_PYTHON_PATH", python)
        .env("CARGO_ENCODED_RUSTFLAGS", "")
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_BUILD_RUSTFLAGS")
        .env_remove("CARGO_TARGET_X86_64_UNKNOWN_LINUX_GNU_RUSTFLAGS")
        .env("CARGO_PROFILE_RELEASE_STRIP", "symbols")
        .status()
        .map_err(|e| format!("cannot run {}: {e}", zigbuild.display()))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "cargo-zigbuild {} failed ({status})",
            args.join(" ")
        ))
    }
}

/// Run cargo (the one running xtask, via `$CARGO`) in the workspace root.
pub fn cargo(args: &[&str]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(workspace_root())
        .args(args)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("cargo {} failed ({status})", args.join(" ")))
    }
}

/// The FMI 2.0 functions missing from the dynamic symbol table of an ELF shared library.
pub fn missing_fmi2_symbols(elf: &[u8]) -> Result<Vec<&'static str>, String> {
    missing_symbols(elf, FmiVersion::Fmi2)
}

/// The functions of `version` missing from the dynamic symbol table of an ELF shared library.
fn missing_symbols(elf: &[u8], version: FmiVersion) -> Result<Vec<&'static str>, String> {
    use object::read::elf::ElfFile64;
    use object::{Object, ObjectSymbol};
    let file = ElfFile64::<object::Endianness>::parse(elf)
        .map_err(|e| format!("not a 64-bit ELF shared library: {e}"))?;
    let defined: std::collections::BTreeSet<&str> = file
        .dynamic_symbols()
        .filter(|s| !s.is_undefined() && s.is_global())
        .filter_map(|s| s.name().ok())
        .collect();
    Ok(version
        .functions()
        .iter()
        .copied()
        .filter(|f| !defined.contains(f))
        .collect())
}

/// Libraries a shipped binary may need: glibc's own (every glibc system has them) and
/// libgcc_s (the unwinder of GCC-built systems). `ld-linux-x86-64.so.2` is glibc's dynamic
/// loader, present wherever a dynamically linked program runs; a shared library with
/// thread-locals (Rust's standard library has them) needs its `__tls_get_addr`.
pub const ALLOWED_LIBRARIES: &[&str] = &[
    "libc.so.6",
    "libm.so.6",
    "libdl.so.2",
    "libpthread.so.0",
    "libgcc_s.so.1",
    "ld-linux-x86-64.so.2",
];
/// The newest `GCC_x.y.z` symbol version of libgcc_s allowed (GCC 4.8, the compiler of the
/// glibc 2.17 distributions, CentOS/RHEL 7).
pub const BASELINE_GCC: [u32; 3] = [4, 8, 0];

/// What an ELF shared library needs from the system's dynamic loader.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Linkage {
    /// `DT_NEEDED` libraries, in file order.
    pub needed: Vec<String>,
    /// Required symbol versions `(library, version)` from `.gnu.version_r`, sorted. The loader
    /// refuses the library if any of them is missing, used by a symbol or not.
    pub versions: Vec<(String, String)>,
    /// The newest `GLIBC_x.y[.z]` among them (`None` if none is versioned).
    pub glibc: Option<[u32; 3]>,
}

/// `x.y[.z]` after `prefix` in a version name (`GLIBC_2.2.5` -> `[2, 2, 5]`).
fn parse_version(name: &str, prefix: &str) -> Option<[u32; 3]> {
    let rest = name.strip_prefix(prefix)?;
    let mut v = [0u32; 3];
    let mut n = 0;
    for (i, part) in rest.split('.').enumerate() {
        *v.get_mut(i)? = part.parse().ok()?;
        n = i + 1;
    }
    (n >= 2).then_some(v)
}

/// `2.17` or `2.2.5`.
pub fn version_string(v: [u32; 3]) -> String {
    if v[2] == 0 {
        format!("{}.{}", v[0], v[1])
    } else {
        format!("{}.{}.{}", v[0], v[1], v[2])
    }
}

/// Reads the libraries and symbol versions an x86-64 ELF shared library needs.
pub fn linkage(elf: &[u8]) -> Result<Linkage, String> {
    use object::read::elf::ElfFile64;
    let file = ElfFile64::<object::Endianness>::parse(elf)
        .map_err(|e| format!("not a 64-bit ELF shared library: {e}"))?;
    if file.elf_header().e_machine.get(file.endian()) != object::elf::EM_X86_64 {
        return Err("not an x86-64 binary".into());
    }
    let endian = file.endian();
    let sections = file.elf_section_table();
    let dynamic = sections
        .dynamic_table(endian, elf)
        .map_err(|e| format!("dynamic section: {e}"))?;
    let mut needed = Vec::new();
    for d in dynamic.iter() {
        if d.tag == object::elf::DT_NEEDED {
            let name = dynamic.string(d).map_err(|e| format!("DT_NEEDED: {e}"))?;
            needed.push(String::from_utf8_lossy(name).into_owned());
        }
    }
    let mut versions = Vec::new();
    if let Some((mut needs, link)) = sections
        .gnu_verneed(endian, elf)
        .map_err(|e| format!(".gnu.version_r: {e}"))?
    {
        let strings = sections
            .strings(endian, elf, link)
            .map_err(|e| format!(".gnu.version_r strings: {e}"))?;
        while let Some((need, mut auxs)) = needs.next().map_err(|e| e.to_string())? {
            let lib = need.file(endian, strings).map_err(|e| e.to_string())?;
            let lib = String::from_utf8_lossy(lib).into_owned();
            while let Some(aux) = auxs.next().map_err(|e| e.to_string())? {
                let v = aux.name(endian, strings).map_err(|e| e.to_string())?;
                versions.push((lib.clone(), String::from_utf8_lossy(v).into_owned()));
            }
        }
    }
    versions.sort();
    versions.dedup();
    let glibc = versions
        .iter()
        .filter_map(|(_, v)| parse_version(v, "GLIBC_"))
        .max();
    Ok(Linkage {
        needed,
        versions,
        glibc,
    })
}

/// Undefined dynamic symbols bound to `version` of `library` (for error messages).
fn symbols_needing(elf: &[u8], library: &str, version: &str) -> Vec<String> {
    use object::read::elf::ElfFile64;
    use object::{Object, ObjectSymbol};
    let Ok(file) = ElfFile64::<object::Endianness>::parse(elf) else {
        return Vec::new();
    };
    let Ok(Some(table)) = file.elf_section_table().versions(file.endian(), elf) else {
        return Vec::new();
    };
    let mut names: Vec<String> = file
        .dynamic_symbols()
        .filter(|s| s.is_undefined())
        .filter(|s| {
            let index = table.version_index(file.endian(), s.index());
            matches!(table.version(index), Ok(Some(v))
                if v.name() == version.as_bytes() && v.file() == Some(library.as_bytes()))
        })
        .filter_map(|s| s.name().ok().map(str::to_string))
        .collect();
    names.sort();
    names
}

/// [`linkage`], refused unless every library is in [`ALLOWED_LIBRARIES`], every `GLIBC_*`
/// version is at most `glibc_max` (and not `GLIBC_PRIVATE`), every libgcc_s version at most
/// [`BASELINE_GCC`], and no other versioned library is needed. The error lists every violation
/// with the symbols that cause it.
pub fn check_linkage(elf: &[u8], glibc_max: [u32; 3]) -> Result<Linkage, String> {
    let found = linkage(elf)?;
    let mut problems = Vec::new();
    for lib in &found.needed {
        if !ALLOWED_LIBRARIES.contains(&lib.as_str()) {
            problems.push(format!(
                "needs {lib} (allowed: {})",
                ALLOWED_LIBRARIES.join(", ")
            ));
        }
    }
    for (lib, version) in &found.versions {
        let too_new = if let Some(v) = parse_version(version, "GLIBC_") {
            (v > glibc_max).then(|| format!("newer than GLIBC_{}", version_string(glibc_max)))
        } else if let Some(v) = parse_version(version, "GCC_") {
            (v > BASELINE_GCC).then(|| format!("newer than GCC_{}", version_string(BASELINE_GCC)))
        } else {
            Some("not a public glibc or libgcc_s version".to_string())
        };
        if let Some(why) = too_new {
            let symbols = symbols_needing(elf, lib, version);
            problems.push(format!(
                "needs {version} from {lib} ({why}){}{}",
                if symbols.is_empty() { "" } else { ": " },
                symbols.join(", ")
            ));
        }
    }
    if problems.is_empty() {
        Ok(found)
    } else {
        Err(format!(
            "does not load on glibc {}: {}",
            version_string(glibc_max),
            problems.join("; ")
        ))
    }
}

/// The "Platform" section of a unit's HTML page.
fn platform_html(linkage: &Linkage, build: Build) -> String {
    let needs = linkage
        .glibc
        .map(|v| format!("GLIBC_{}", version_string(v)))
        .unwrap_or_else(|| "no versioned glibc symbol".into());
    let libraries = linkage.needed.join(", ");
    match build {
        Build::Baseline => format!(
            "<h2>Platform</h2>\n<p>Runs on Linux x86-64 with glibc \u{2265} {base} (generic \
             x86-64 code, linked against the glibc {base} symbol set). The newest symbol \
             version the binary needs is {needs}; it needs only {libraries}.</p>\n",
            base = version_string(BASELINE_GLIBC),
        ),
        Build::Host => format!(
            "<h2>Platform</h2>\n<p>Development build linked against the build machine's glibc: \
             needs {needs} and {libraries}. Not for distribution; the shipped build \
             (<code>cargo xtask fmu</code>) runs on glibc \u{2265} {base}.</p>\n",
            base = version_string(BASELINE_GLIBC),
        ),
    }
}

/// `html` with `section` inserted before `</body>` (appended if there is none).
fn with_platform_section(html: &str, section: &str) -> String {
    match html.rfind("</body>") {
        Some(at) => format!("{}{section}{}", &html[..at], &html[at..]),
        None => format!("{html}{section}"),
    }
}

/// Every `.so` in an archive (`.fmu` or `.ssp`), also inside archives it contains (an SSP's
/// `resources/*.fmu`): `(path in the archive, bytes)`, nested paths joined with `!/`.
fn archive_binaries(bytes: &[u8], prefix: &str) -> Result<Vec<(String, Vec<u8>)>, String> {
    let mut zip =
        ZipArchive::new(std::io::Cursor::new(bytes)).map_err(|e| format!("{prefix}{e}"))?;
    let mut found = Vec::new();
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).map_err(|e| format!("{prefix}{e}"))?;
        let name = f.name().to_string();
        if !(name.ends_with(".so") || name.ends_with(".fmu")) {
            continue;
        }
        let mut data = Vec::new();
        f.read_to_end(&mut data)
            .map_err(|e| format!("{prefix}{name}: {e}"))?;
        if name.ends_with(".so") {
            found.push((format!("{prefix}{name}"), data));
        } else {
            found.extend(archive_binaries(&data, &format!("{prefix}{name}!/"))?);
        }
    }
    Ok(found)
}

/// [`check_linkage`] on every `.so` of the archive at `path` (nested archives included), against
/// the glibc baseline; returns each binary's path in the archive and what it needs.
pub fn check_archive_linkage(path: &Path) -> Result<Vec<(String, Linkage)>, String> {
    let bytes = fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut checked = Vec::new();
    for (name, so) in archive_binaries(&bytes, "")? {
        let linkage = check_linkage(&so, BASELINE_GLIBC)
            .map_err(|e| format!("{}: {name}: {e}", path.display()))?;
        checked.push((name, linkage));
    }
    if checked.is_empty() {
        return Err(format!(
            "{}: no shared library in the archive",
            path.display()
        ));
    }
    Ok(checked)
}

/// The three archive entries `(name, bytes)` of an FMU, in archive order.
pub fn fmu_entries(spec: &FmuSpec) -> Result<Vec<(String, Vec<u8>)>, String> {
    let id = spec.info.model_identifier;
    let xml = model_description_fmi2(spec.info, spec.variables)
        .map_err(|e| format!("{id}: invalid model description:\n  {}", e.join("\n  ")))?;
    let binary = fs::read(&spec.shared_library)
        .map_err(|e| format!("{id}: cannot read {}: {e}", spec.shared_library.display()))?;
    if spec.check_symbols {
        let missing = missing_fmi2_symbols(&binary)
            .map_err(|e| format!("{id}: {}: {e}", spec.shared_library.display()))?;
        if !missing.is_empty() {
            return Err(format!(
                "{id}: {} does not export {}",
                spec.shared_library.display(),
                missing.join(", ")
            ));
        }
    }
    Ok(entries_from_parts(
        id,
        xml,
        documentation_html(spec.info, spec.variables),
        binary,
    ))
}

/// The archive entries of an FMU from its parts.
pub fn entries_from_parts(
    id: &str,
    xml: String,
    html: String,
    binary: Vec<u8>,
) -> Vec<(String, Vec<u8>)> {
    entries_for(FmiVersion::Fmi2, id, xml, html, binary)
}

/// The archive entries of an FMU of `version` from its parts.
fn entries_for(
    version: FmiVersion,
    id: &str,
    xml: String,
    html: String,
    binary: Vec<u8>,
) -> Vec<(String, Vec<u8>)> {
    vec![
        ("modelDescription.xml".to_string(), xml.into_bytes()),
        (format!("{}/{id}.so", version.platform_dir()), binary),
        ("documentation/index.html".to_string(), html.into_bytes()),
    ]
}

/// Packages one of the project's FMU crates: builds nothing (call [`build_cdylibs_baseline`] or
/// [`build_cdylibs`] first), runs the crate's `<id>-describe` binary for the XML (FMI 3:
/// `--fmi3`) and the HTML page, checks the library's symbols (and, for the baseline, its glibc
/// needs), and writes `<out_dir>/<file name of version>`: the same shared library for either
/// version (it exports both function sets).
/// The HTML page gains a "Platform" section with what the binary needs from the system.
pub fn package_crate_version(
    build: Build,
    package: &str,
    id: &str,
    out_dir: &Path,
    version: FmiVersion,
) -> Result<PathBuf, String> {
    let release = build.profile_dir();
    let describe = release.join(format!("{id}-describe"));
    let run = |args: &[&str]| -> Result<String, String> {
        let out = Command::new(&describe)
            .args(args)
            .output()
            .map_err(|e| format!("cannot run {}: {e}", describe.display()))?;
        if !out.status.success() {
            return Err(format!("{id}: {}", String::from_utf8_lossy(&out.stderr)));
        }
        String::from_utf8(out.stdout).map_err(|e| e.to_string())
    };
    let xml = match version {
        FmiVersion::Fmi2 => run(&[])?,
        FmiVersion::Fmi3 => run(&["--fmi3"])?,
    };
    let html = run(&["--html"])?;
    let so = cdylib_path(&release, package);
    let binary = fs::read(&so).map_err(|e| format!("{id}: cannot read {}: {e}", so.display()))?;
    let missing = missing_symbols(&binary, version)?;
    if !missing.is_empty() {
        return Err(format!(
            "{id}: {} does not export {}",
            so.display(),
            missing.join(", ")
        ));
    }
    let linkage = match build {
        Build::Baseline => check_linkage(&binary, BASELINE_GLIBC),
        Build::Host => linkage(&binary),
    }
    .map_err(|e| format!("{id}: {}: {e}", so.display()))?;
    let html = with_platform_section(&html, &platform_html(&linkage, build));
    let bytes = zip_entries(&entries_for(version, id, xml, html, binary))?;
    write_atomically(&out_dir.join(version.file_name(id)), &bytes)
}

/// Write `bytes` to `path` via a temporary file and a rename; returns `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<PathBuf, String> {
    let out_dir = path.parent().ok_or("no parent directory")?;
    fs::create_dir_all(out_dir).map_err(|e| format!("create {}: {e}", out_dir.display()))?;
    let path = path.to_path_buf();
    let tmp = path.with_extension("tmp");
    fs::write(&tmp, bytes).map_err(|e| format!("write {}: {e}", tmp.display()))?;
    fs::rename(&tmp, &path).map_err(|e| format!("rename to {}: {e}", path.display()))?;
    Ok(path)
}

/// Zip entries into `.fmu` bytes (deflate, fixed timestamp; `.so` files executable).
pub fn zip_entries(entries: &[(String, Vec<u8>)]) -> Result<Vec<u8>, String> {
    let mut zw = ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, bytes) in entries {
        check_entry_name(name)?;
        let mode = if name.ends_with(".so") { 0o755 } else { 0o644 };
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .last_modified_time(DateTime::default())
            .unix_permissions(mode);
        zw.start_file(name.as_str(), options)
            .map_err(|e| format!("zip {name}: {e}"))?;
        zw.write_all(bytes)
            .map_err(|e| format!("zip {name}: {e}"))?;
    }
    let cursor = zw.finish().map_err(|e| format!("zip: {e}"))?;
    Ok(cursor.into_inner())
}

/// FMI archive paths: relative, `/`-separated, no `.`/`..` components, no leading `./` or `/`.
fn check_entry_name(name: &str) -> Result<(), String> {
    let bad = name.is_empty()
        || name.starts_with('/')
        || name.contains('\\')
        || name
            .split('/')
            .any(|c| c.is_empty() || c == "." || c == "..");
    if bad {
        Err(format!("invalid archive entry name {name:?}"))
    } else {
        Ok(())
    }
}

/// Write `<out_dir>/<modelIdentifier>.fmu` (via a temporary file and rename); returns its path.
pub fn write_fmu(spec: &FmuSpec, out_dir: &Path) -> Result<PathBuf, String> {
    let bytes = zip_entries(&fmu_entries(spec)?)?;
    fs::create_dir_all(out_dir).map_err(|e| format!("create {}: {e}", out_dir.display()))?;
    let path = out_dir.join(format!("{}.fmu", spec.info.model_identifier));
    let tmp = path.with_extension("fmu.tmp");
    fs::write(&tmp, &bytes).map_err(|e| format!("write {}: {e}", tmp.display()))?;
    fs::rename(&tmp, &path).map_err(|e| format!("rename to {}: {e}", path.display()))?;
    Ok(path)
}

/// What [`check_fmu`] found in an archive.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FmuReport {
    /// Entry names in archive order.
    pub entries: Vec<String>,
    /// `modelIdentifier` from the XML.
    pub model_identifier: String,
    /// `guid` from the XML.
    pub guid: String,
}

/// Attribute `name` of the first element `element` in `xml`.
fn xml_attribute(xml: &str, element: &str, name: &str) -> Result<Option<String>, String> {
    use quick_xml::events::Event;
    let mut r = quick_xml::Reader::from_str(xml);
    loop {
        match r
            .read_event()
            .map_err(|e| format!("modelDescription.xml: {e}"))?
        {
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == element.as_bytes() => {
                for a in e.attributes() {
                    let a = a.map_err(|e| format!("modelDescription.xml: {e}"))?;
                    if a.key.as_ref() == name.as_bytes() {
                        let v = a
                            .unescape_value()
                            .map_err(|e| format!("modelDescription.xml: {e}"))?;
                        return Ok(Some(v.into_owned()));
                    }
                }
                return Ok(None);
            }
            Event::Eof => return Ok(None),
            _ => {}
        }
    }
}

/// Check an `.fmu` file: entry names, `modelDescription.xml` present and parseable, the
/// `binaries/linux64/<modelIdentifier>.so` present and exporting every FMI 2.0 function (when
/// `check_symbols`).
pub fn check_fmu(path: &Path, check_symbols: bool) -> Result<FmuReport, String> {
    let file = fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = ZipArchive::new(file).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut entries = Vec::new();
    for i in 0..zip.len() {
        let f = zip
            .by_index(i)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        check_entry_name(f.name())?;
        entries.push(f.name().to_string());
    }
    let read = |zip: &mut ZipArchive<fs::File>, name: &str| -> Result<Vec<u8>, String> {
        let mut f = zip
            .by_name(name)
            .map_err(|e| format!("{}: no {name}: {e}", path.display()))?;
        let mut buf = Vec::new();
        f.read_to_end(&mut buf)
            .map_err(|e| format!("{}: read {name}: {e}", path.display()))?;
        Ok(buf)
    };
    let xml = String::from_utf8(read(&mut zip, "modelDescription.xml")?)
        .map_err(|e| format!("modelDescription.xml is not UTF-8: {e}"))?;
    let fmi_version = xml_attribute(&xml, "fmiModelDescription", "fmiVersion")?;
    let (version, token_attr) = match fmi_version.as_deref() {
        Some("2.0") => (FmiVersion::Fmi2, "guid"),
        Some("3.0") => (FmiVersion::Fmi3, "instantiationToken"),
        other => {
            return Err(format!(
                "fmiVersion is {other:?}, expected \"2.0\" or \"3.0\""
            ))
        }
    };
    let guid = xml_attribute(&xml, "fmiModelDescription", token_attr)?
        .ok_or_else(|| format!("modelDescription.xml has no {token_attr}"))?;
    let id = xml_attribute(&xml, "CoSimulation", "modelIdentifier")?
        .ok_or("modelDescription.xml has no <CoSimulation modelIdentifier=...>")?;
    let so = read(&mut zip, &format!("{}/{id}.so", version.platform_dir()))?;
    if check_symbols {
        let missing = missing_symbols(&so, version)?;
        if !missing.is_empty() {
            return Err(format!("{id}.so does not export {}", missing.join(", ")));
        }
    }
    Ok(FmuReport {
        entries,
        model_identifier: id,
        guid,
    })
}

/// A markdown table of a model description's variables (name, causality, variability, type,
/// unit, start, description), for `docs/VARIABLES.md`.
pub fn variables_markdown(xml: &str) -> Result<String, String> {
    use quick_xml::events::Event;
    let mut r = quick_xml::Reader::from_str(xml);
    let mut out = String::from(
        "| name | causality | variability | type | unit | start | description |\n|---|---|---|---|---|---|---|\n",
    );
    let mut row: Option<Vec<(String, String)>> = None;
    loop {
        match r
            .read_event()
            .map_err(|e| format!("modelDescription.xml: {e}"))?
        {
            Event::Start(e) if e.name().as_ref() == b"ScalarVariable" => {
                let mut attrs = Vec::new();
                for a in e.attributes() {
                    let a = a.map_err(|e| e.to_string())?;
                    let v = a.unescape_value().map_err(|e| e.to_string())?;
                    attrs.push((
                        String::from_utf8_lossy(a.key.as_ref()).into_owned(),
                        v.into_owned(),
                    ));
                }
                row = Some(attrs);
            }
            Event::Empty(e) if row.is_some() => {
                let ty = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                let mut attrs = row.take().unwrap_or_default();
                attrs.push(("type".into(), ty));
                for a in e.attributes() {
                    let a = a.map_err(|e| e.to_string())?;
                    let v = a.unescape_value().map_err(|e| e.to_string())?;
                    attrs.push((
                        String::from_utf8_lossy(a.key.as_ref()).into_owned(),
                        v.into_owned(),
                    ));
                }
                let get = |k: &str| {
                    attrs
                        .iter()
                        .find(|(n, _)| n == k)
                        .map(|(_, v)| v.replace('|', "\\|"))
                        .unwrap_or_default()
                };
                let causality = match get("causality").as_str() {
                    "" => "local".to_string(),
                    c => c.to_string(),
                };
                let variability = match get("variability").as_str() {
                    "" => "continuous".to_string(),
                    v => v.to_string(),
                };
                let start = get("start");
                let start = if start.len() > 40 {
                    format!("{}…", &start[..40])
                } else {
                    start
                };
                out.push_str(&format!(
                    "| `{}` | {causality} | {variability} | {} | {} | {start} | {} |\n",
                    get("name"),
                    get("type"),
                    get("unit"),
                    get("description")
                ));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_glue::{Capabilities, Variable};

    const INFO: ModelInfo = ModelInfo {
        capabilities: Capabilities::ALL_BUT_DIRECTIONAL_DERIVATIVE,
        ..ModelInfo::new("demo_unit", "packaging test", "0.1")
    };
    const VARS: &[Variable] = &[
        Variable::real_input("u", 0, 0.0).unit("N"),
        Variable::real_output("y", 1, 0.0)
            .unit("m")
            .depends_on(&[0]),
    ];

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("xtask-fmu-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn fake_spec(dir: &Path) -> FmuSpec<'static> {
        let so = dir.join("libdemo.so");
        fs::write(&so, b"\x7fELF not really").unwrap();
        FmuSpec {
            check_symbols: false,
            ..FmuSpec::new(&INFO, VARS, so)
        }
    }

    #[test]
    fn writes_a_well_formed_reproducible_archive() {
        let dir = temp_dir("write");
        let spec = fake_spec(&dir);
        let path = write_fmu(&spec, &dir.join("out")).unwrap();
        assert_eq!(path.file_name().unwrap(), "demo_unit.fmu");
        let report = check_fmu(&path, false).unwrap();
        assert_eq!(
            report.entries,
            [
                "modelDescription.xml",
                "binaries/linux64/demo_unit.so",
                "documentation/index.html"
            ]
        );
        assert_eq!(report.model_identifier, "demo_unit");
        assert_eq!(
            report.guid,
            fmi_glue::token::instantiation_token(&INFO, VARS).as_str()
        );
        // Binary stored unchanged, deflated, executable.
        let mut zip = ZipArchive::new(fs::File::open(&path).unwrap()).unwrap();
        let mut so = zip.by_name("binaries/linux64/demo_unit.so").unwrap();
        assert_eq!(so.compression(), CompressionMethod::Deflated);
        assert_eq!(so.unix_mode().map(|m| m & 0o777), Some(0o755));
        let mut bytes = Vec::new();
        so.read_to_end(&mut bytes).unwrap();
        assert_eq!(bytes, b"\x7fELF not really");
        drop(so);
        // Same inputs, same bytes.
        let first = fs::read(&path).unwrap();
        write_fmu(&spec, &dir.join("out")).unwrap();
        assert_eq!(fs::read(&path).unwrap(), first);
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn symbol_check_rejects_binaries_without_the_fmi_functions() {
        // Not an ELF at all.
        let dir = temp_dir("sym");
        let spec = FmuSpec::new(&INFO, VARS, fake_spec(&dir).shared_library);
        let e = write_fmu(&spec, &dir).unwrap_err();
        assert!(e.contains("not a 64-bit ELF"), "{e}");
        // A real ELF (this test binary) that exports none of them.
        let exe = fs::read(std::env::current_exe().unwrap()).unwrap();
        let missing = missing_fmi2_symbols(&exe).unwrap();
        assert_eq!(missing.len(), fmi_glue::fmi2::EXPORTED_FUNCTIONS.len());
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn invalid_tables_and_paths_are_reported() {
        let dir = temp_dir("bad");
        const BAD: &[Variable] = &[Variable::real_input("u", 0, 0.0).unit("furlong")];
        let spec = FmuSpec {
            variables: BAD,
            ..fake_spec(&dir)
        };
        let e = write_fmu(&spec, &dir).unwrap_err();
        assert!(e.contains("furlong"), "{e}");
        for bad in ["/abs", "./rel", "a\\b", "a//b", "a/../b", ""] {
            assert!(check_entry_name(bad).is_err(), "{bad:?}");
        }
        check_entry_name("binaries/linux64/x.so").unwrap();
        let missing = dir.join("nope.so");
        let spec = FmuSpec {
            shared_library: missing,
            ..fake_spec(&dir)
        };
        assert!(write_fmu(&spec, &dir).unwrap_err().contains("cannot read"));
        let _ = fs::remove_dir_all(&dir);
    }

    /// A minimal x86-64 ELF shared library that needs `libraries` (`DT_NEEDED`) and has one
    /// undefined dynamic symbol per `(library, version, symbol)`, bound to that version (the
    /// library and version recorded in `.gnu.version_r`, as a linker writes them).
    fn synthetic_elf(
        libraries: &[&'static str],
        needs: &[(&'static str, &'static str, &'static str)],
    ) -> Vec<u8> {
        use object::elf;
        use object::write::elf::{FileHeader, Sym, Vernaux, Verneed, Writer};
        let mut buf = Vec::new();
        let mut w = Writer::new(object::Endianness::Little, true, &mut buf);
        w.reserve_file_header();
        w.reserve_null_section_index();
        w.reserve_dynsym_section_index();
        w.reserve_dynstr_section_index();
        w.reserve_gnu_versym_section_index();
        w.reserve_gnu_verneed_section_index();
        w.reserve_dynamic_section_index();
        w.reserve_shstrtab_section_index();
        let lib_ids: Vec<_> = libraries
            .iter()
            .map(|l| w.add_dynamic_string(l.as_bytes()))
            .collect();
        // Version groups per library; version index 2, 3, ... in order of appearance.
        let mut groups: Vec<(&'static str, Vec<&'static str>)> = Vec::new();
        for &(lib, version, _) in needs {
            match groups.iter_mut().find(|g| g.0 == lib) {
                Some(g) if !g.1.contains(&version) => g.1.push(version),
                Some(_) => {}
                None => groups.push((lib, vec![version])),
            }
        }
        let mut version_index = Vec::new();
        let mut next = 2u16;
        for (lib, versions) in &groups {
            for v in versions {
                version_index.push((*lib, *v, next));
                next += 1;
            }
        }
        let group_ids: Vec<_> = groups
            .iter()
            .map(|(lib, versions)| {
                let file = w.add_dynamic_string(lib.as_bytes());
                let names: Vec<_> = versions
                    .iter()
                    .map(|v| w.add_dynamic_string(v.as_bytes()))
                    .collect();
                (file, names)
            })
            .collect();
        w.reserve_null_dynamic_symbol_index();
        let symbol_ids: Vec<_> = needs
            .iter()
            .map(|n| {
                w.reserve_dynamic_symbol_index();
                w.add_dynamic_string(n.2.as_bytes())
            })
            .collect();
        w.reserve_dynsym();
        w.reserve_dynstr();
        w.reserve_gnu_versym();
        w.reserve_gnu_verneed(groups.len(), version_index.len());
        w.reserve_dynamic(libraries.len() + 1);
        w.reserve_shstrtab();
        w.reserve_section_headers();

        w.write_file_header(&FileHeader {
            os_abi: elf::ELFOSABI_NONE,
            abi_version: 0,
            e_type: elf::ET_DYN,
            e_machine: elf::EM_X86_64,
            e_entry: 0,
            e_flags: 0,
        })
        .unwrap();
        w.write_null_dynamic_symbol();
        for id in &symbol_ids {
            w.write_dynamic_symbol(&Sym {
                name: Some(*id),
                section: None,
                st_info: (elf::STB_GLOBAL << 4) | elf::STT_FUNC,
                st_other: 0,
                st_shndx: elf::SHN_UNDEF,
                st_value: 0,
                st_size: 0,
            });
        }
        w.write_dynstr();
        w.write_null_gnu_versym();
        for &(lib, version, _) in needs {
            let index = version_index
                .iter()
                .find(|v| v.0 == lib && v.1 == version)
                .unwrap()
                .2;
            w.write_gnu_versym(index);
        }
        w.write_align_gnu_verneed();
        let mut index = 2u16;
        for (file, names) in &group_ids {
            w.write_gnu_verneed(&Verneed {
                version: elf::VER_NEED_CURRENT,
                aux_count: names.len() as u16,
                file: *file,
            });
            for name in names {
                w.write_gnu_vernaux(&Vernaux {
                    flags: 0,
                    index,
                    name: *name,
                });
                index += 1;
            }
        }
        w.write_align_dynamic();
        for id in &lib_ids {
            w.write_dynamic_string(elf::DT_NEEDED, *id).unwrap();
        }
        w.write_dynamic(elf::DT_NULL, 0).unwrap();
        w.write_shstrtab();
        w.write_null_section_header();
        w.write_dynsym_section_header(0, 1);
        w.write_dynstr_section_header(0);
        w.write_gnu_versym_section_header(0);
        w.write_gnu_verneed_section_header(0);
        w.write_dynamic_section_header(0);
        w.write_shstrtab_section_header();
        buf
    }

    /// What a baseline build links to (see the README): glibc's libraries and the loader.
    const BASELINE_LIBS: &[&str] = &["libm.so.6", "libc.so.6", "ld-linux-x86-64.so.2"];
    const BASELINE_NEEDS: &[(&str, &str, &str)] = &[
        ("libc.so.6", "GLIBC_2.2.5", "malloc"),
        ("libc.so.6", "GLIBC_2.14", "memcpy"),
        ("libm.so.6", "GLIBC_2.2.5", "cos"),
        ("ld-linux-x86-64.so.2", "GLIBC_2.3", "__tls_get_addr"),
    ];

    fn with(extra: (&'static str, &'static str, &'static str)) -> Vec<u8> {
        let mut needs = BASELINE_NEEDS.to_vec();
        needs.push(extra);
        synthetic_elf(BASELINE_LIBS, &needs)
    }

    #[test]
    fn linkage_is_read_from_the_dynamic_section_and_version_needs() {
        let l = check_linkage(
            &synthetic_elf(BASELINE_LIBS, BASELINE_NEEDS),
            BASELINE_GLIBC,
        )
        .unwrap();
        assert_eq!(l.needed, BASELINE_LIBS);
        assert_eq!(l.glibc, Some([2, 14, 0]));
        assert!(l
            .versions
            .contains(&("ld-linux-x86-64.so.2".into(), "GLIBC_2.3".into())));
        assert_eq!(l.versions.len(), 4);
        // The baseline itself is allowed, and so are libgcc_s's old versions.
        check_linkage(
            &with(("libc.so.6", "GLIBC_2.17", "clock_gettime")),
            BASELINE_GLIBC,
        )
        .unwrap();
        check_linkage(
            &with(("libgcc_s.so.1", "GCC_4.2.0", "_Unwind_Resume")),
            BASELINE_GLIBC,
        )
        .unwrap();
        // A real binary of this machine parses too.
        let exe = fs::read(std::env::current_exe().unwrap()).unwrap();
        assert!(linkage(&exe)
            .unwrap()
            .needed
            .iter()
            .any(|l| l == "libc.so.6"));
    }

    #[test]
    fn linkage_check_refuses_newer_glibc_private_versions_and_other_libraries() {
        // What this machine's glibc gives Rust's standard library: refused, naming the symbol.
        let e = check_linkage(
            &with(("libc.so.6", "GLIBC_2.34", "pthread_key_create")),
            BASELINE_GLIBC,
        )
        .unwrap_err();
        assert!(
            e.contains("GLIBC_2.34") && e.contains("pthread_key_create"),
            "{e}"
        );
        // One past the baseline.
        let e = check_linkage(&with(("libc.so.6", "GLIBC_2.18", "x")), BASELINE_GLIBC).unwrap_err();
        assert!(e.contains("GLIBC_2.18"), "{e}");
        // Also from the math library, and a stricter baseline refuses what 2.17 allows.
        assert!(check_linkage(&with(("libm.so.6", "GLIBC_2.29", "exp")), BASELINE_GLIBC).is_err());
        assert!(check_linkage(&synthetic_elf(BASELINE_LIBS, BASELINE_NEEDS), [2, 12, 0]).is_err());
        let e = check_linkage(
            &with(("libc.so.6", "GLIBC_PRIVATE", "_dl_x")),
            BASELINE_GLIBC,
        )
        .unwrap_err();
        assert!(e.contains("GLIBC_PRIVATE"), "{e}");
        let e = check_linkage(
            &with(("libgcc_s.so.1", "GCC_7.0.0", "__cpu_x")),
            BASELINE_GLIBC,
        )
        .unwrap_err();
        assert!(e.contains("GCC_7.0.0"), "{e}");
        for lib in ["libstdc++.so.6", "librt.so.1", "libz.so.1"] {
            let e = check_linkage(&synthetic_elf(&[lib, "libc.so.6"], &[]), BASELINE_GLIBC)
                .unwrap_err();
            assert!(e.contains(lib), "{e}");
        }
        // Every problem is reported, not just the first.
        let e = check_linkage(
            &synthetic_elf(
                &["libstdc++.so.6", "libc.so.6"],
                &[
                    ("libc.so.6", "GLIBC_2.33", "stat64"),
                    ("libc.so.6", "GLIBC_2.30", "gettid"),
                ],
            ),
            BASELINE_GLIBC,
        )
        .unwrap_err();
        assert!(
            e.contains("libstdc++") && e.contains("stat64") && e.contains("gettid"),
            "{e}"
        );
        assert!(check_linkage(b"\x7fELF not really", BASELINE_GLIBC).is_err());
    }

    #[test]
    fn archive_check_reads_every_binary_also_inside_nested_archives() {
        let dir = temp_dir("linkage");
        let good = synthetic_elf(BASELINE_LIBS, BASELINE_NEEDS);
        let bad = with(("libc.so.6", "GLIBC_2.34", "pthread_key_create"));
        let fmu = |so: &[u8]| {
            zip_entries(&[
                ("modelDescription.xml".into(), b"<x/>".to_vec()),
                ("binaries/linux64/u.so".into(), so.to_vec()),
            ])
            .unwrap()
        };
        let ssp = |fmu: Vec<u8>| {
            zip_entries(&[
                ("SystemStructure.ssd".into(), b"<x/>".to_vec()),
                ("resources/a.fmu".into(), fmu),
            ])
            .unwrap()
        };
        let path = dir.join("good.ssp");
        fs::write(&path, ssp(fmu(&good))).unwrap();
        let checked = check_archive_linkage(&path).unwrap();
        assert_eq!(checked.len(), 1);
        assert_eq!(checked[0].0, "resources/a.fmu!/binaries/linux64/u.so");
        assert_eq!(checked[0].1.glibc, Some([2, 14, 0]));
        fs::write(&path, ssp(fmu(&bad))).unwrap();
        let e = check_archive_linkage(&path).unwrap_err();
        assert!(
            e.contains("resources/a.fmu!/binaries/linux64/u.so") && e.contains("GLIBC_2.34"),
            "{e}"
        );
        let path = dir.join("bad.fmu");
        fs::write(&path, fmu(&bad)).unwrap();
        assert!(check_archive_linkage(&path).is_err());
        // An archive without a binary is not silently "clean".
        fs::write(&path, zip_entries(&[("a.txt".into(), vec![])]).unwrap()).unwrap();
        assert!(check_archive_linkage(&path)
            .unwrap_err()
            .contains("no shared library"));
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn platform_section_goes_into_the_page() {
        let l = linkage(&synthetic_elf(BASELINE_LIBS, BASELINE_NEEDS)).unwrap();
        let section = platform_html(&l, Build::Baseline);
        assert!(section.contains("glibc \u{2265} 2.17") && section.contains("GLIBC_2.14"));
        assert!(section.contains("libm.so.6, libc.so.6, ld-linux-x86-64.so.2"));
        let page = with_platform_section("<html><body><p>x</p></body></html>", &section);
        assert!(
            page.ends_with(&format!("<p>x</p>{section}</body></html>")),
            "{page}"
        );
        assert!(platform_html(&l, Build::Host).contains("Not for distribution"));
        assert_eq!(parse_version("GLIBC_2.2.5", "GLIBC_"), Some([2, 2, 5]));
        assert_eq!(parse_version("GLIBC_PRIVATE", "GLIBC_"), None);
        assert_eq!(parse_version("GLIBC_2", "GLIBC_"), None);
        assert_eq!(version_string([2, 17, 0]), "2.17");
    }

    #[test]
    fn cdylib_paths() {
        assert_eq!(
            cdylib_path(Path::new("/t/release"), "fmu-plant"),
            PathBuf::from("/t/release/libfmu_plant.so")
        );
    }
}
