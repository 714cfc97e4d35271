//! Load/unload cycles: the host that loads a unit's library for every run (fmpy's parameter
//! sweep: load, instantiate, initialise, step, terminate, free, unload). Every cycle here
//! `dlopen`s the unit's shared library, resolves the handful of functions it calls, runs one
//! instance through its life and `dlclose`s the library again, then checks with
//! `RTLD_NOLOAD` that the library is really gone: a library kept resident (linked
//! `-z nodelete`, or pinned by a thread-local destructor it registered) would hide a leak from
//! a host that reloads the same path and cost a whole mapping per run to a host that extracts
//! every run to a fresh folder.
//!
//! Beside the units, the same cycle runs on the small C unit of the runner's tests
//! (`runner/tests/fmus/keeps_callbacks/`, compiled here with the system C compiler): what one
//! cycle costs the host itself (the loader, libc), the baseline the units are held to.
//!
//! Resident memory is per process, so each subject is measured in a child process of its own
//! ([`UnloadReport::parse`] reads the child's `UNLOAD` line).

use std::ffi::{c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::ptr;
use std::time::Instant;

use crate::abi::{self, Callbacks, Log};
use crate::abi3;
use crate::master::Version;
use crate::resources::rss_kb;

/// What a load/unload cycle loads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Subject {
    /// One of the packaged units (`auv_plant`, …) through FMI version `version`.
    Unit {
        /// `modelIdentifier`.
        id: &'static str,
        /// Which archive and which functions.
        version: Version,
    },
    /// The C test unit of the runner's tests (FMI 2): the host's own cost.
    CBaseline,
}

impl Subject {
    /// Every subject: the C baseline, then each unit through FMI 2 and FMI 3.
    pub fn all() -> Vec<Subject> {
        let mut all = vec![Subject::CBaseline];
        for version in Version::ALL {
            for id in [abi::PLANT, abi::CONTROLLER, abi::SENSORS] {
                all.push(Subject::Unit { id, version });
            }
        }
        all
    }

    /// `auv_plant-fmi2`, `auv_controller-fmi3`, `c-baseline`: the name on the command line.
    pub fn name(self) -> String {
        match self {
            Subject::Unit { id, version } => match version {
                Version::Fmi2 => format!("{id}-fmi2"),
                Version::Fmi3 => format!("{id}-fmi3"),
            },
            Subject::CBaseline => "c-baseline".into(),
        }
    }

    /// The subject called `name` (see [`Subject::name`]).
    pub fn from_name(name: &str) -> Result<Subject, String> {
        Subject::all()
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| {
                let names: Vec<String> = Subject::all().into_iter().map(Subject::name).collect();
                format!("unknown subject `{name}` (one of {})", names.join(", "))
            })
    }

    /// FMI version of the functions a cycle calls.
    fn version(self) -> Version {
        match self {
            Subject::Unit { version, .. } => version,
            Subject::CBaseline => Version::Fmi2,
        }
    }
}

/// A subject's shared library, extracted (or compiled) once to a file of its own that every
/// cycle loads; removed on drop.
pub struct Library {
    /// What it is.
    pub subject: Subject,
    /// The `.so` file.
    pub path: PathBuf,
    /// The instantiation token (FMI 2 `guid`, FMI 3 `instantiationToken`).
    pub token: CString,
    dir: PathBuf,
}

impl Drop for Library {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        let _ = std::fs::remove_dir(&self.dir);
    }
}

/// The C test unit's sources (modelDescription.xml and keeps_callbacks.c).
fn c_unit_sources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../runner/tests/fmus/keeps_callbacks")
}

impl Library {
    /// Extract the unit's library from its archive in [`abi::fmu_dir`], or compile the C unit
    /// (`$CC`, else `cc`).
    pub fn prepare(subject: Subject) -> Result<Library, String> {
        let dir = std::env::temp_dir().join(format!(
            "reliability-unload-{}-{}",
            subject.name(),
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let path = dir.join(format!("{}.so", subject.name()));
        let token = match subject {
            Subject::Unit { id, version } => {
                let (archive, entry) = match version {
                    Version::Fmi2 => (format!("{id}.fmu"), format!("binaries/linux64/{id}.so")),
                    Version::Fmi3 => (
                        format!("{id}-fmi3.fmu"),
                        format!("binaries/x86_64-linux/{id}.so"),
                    ),
                };
                let archive = abi::fmu_dir().join(archive);
                let xml = abi::read_entry(&archive, "modelDescription.xml")?;
                let xml = String::from_utf8(xml).map_err(|e| e.to_string())?;
                let token = match version {
                    Version::Fmi2 => abi::parse_model_description(&xml)?.0,
                    Version::Fmi3 => abi3::parse_model_description(&xml)?.0,
                };
                let so = abi::read_entry(&archive, &entry)?;
                std::fs::write(&path, so).map_err(|e| format!("{}: {e}", path.display()))?;
                token
            }
            Subject::CBaseline => {
                let src = c_unit_sources();
                let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
                let status = Command::new(&cc)
                    .args(["-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-o"])
                    .arg(&path)
                    .arg(src.join("keeps_callbacks.c"))
                    .status()
                    .map_err(|e| format!("cannot run the C compiler {cc}: {e}"))?;
                if !status.success() {
                    return Err(format!("compiling the C test unit failed: {status}"));
                }
                let xml = std::fs::read_to_string(src.join("modelDescription.xml"))
                    .map_err(|e| format!("{}: {e}", src.display()))?;
                abi::parse_model_description(&xml)?.0
            }
        };
        Ok(Library {
            subject,
            path,
            token: CString::new(token).map_err(|e| e.to_string())?,
            dir,
        })
    }

    fn c_path(&self) -> Result<CString, String> {
        CString::new(self.path.to_str().ok_or("non-UTF-8 temp path")?).map_err(|e| e.to_string())
    }

    /// One cycle: `dlopen` → instantiate → initialise → one step of 0.02 s → terminate → free
    /// → `dlclose`, and the library must be unmapped afterwards.
    pub fn cycle(&self, k: usize) -> Result<(), String> {
        let path = self.c_path()?;
        // SAFETY: loading a shared library runs its initialisers; these are the project's
        // units and its C test unit.
        let lib = unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if lib.is_null() {
            return Err(format!("dlopen {}: {}", self.path.display(), dl_error()));
        }
        let name = CString::new(format!("unload{k}")).map_err(|e| e.to_string())?;
        let life = match self.subject.version() {
            // SAFETY: `lib` is a live handle of an FMI library of that version.
            Version::Fmi2 => unsafe { life_fmi2(lib, &name, &self.token) },
            // SAFETY: `lib` is a live handle of an FMI 3 library (the subject's version).
            Version::Fmi3 => unsafe { life_fmi3(lib, &name, &self.token) },
        };
        // SAFETY: `lib` came from dlopen above and nothing of it is used after this.
        if unsafe { libc::dlclose(lib) } != 0 {
            return Err(format!("dlclose {}: {}", self.path.display(), dl_error()));
        }
        life.map_err(|e| format!("{} cycle {k}: {e}", self.subject.name()))?;
        // SAFETY: RTLD_NOLOAD only looks the path up among the loaded objects.
        let still = unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_NOLOAD) };
        if !still.is_null() {
            // SAFETY: balances the reference the NOLOAD lookup took.
            unsafe { libc::dlclose(still) };
            return Err(format!(
                "{} cycle {k}: the library is still loaded after dlclose (kept resident: \
                 linked nodelete, or pinned by a thread-local destructor it registered)",
                self.subject.name()
            ));
        }
        Ok(())
    }
}

fn dl_error() -> String {
    // SAFETY: dlerror returns NULL or a NUL-terminated string.
    let e = unsafe { libc::dlerror() };
    if e.is_null() {
        "unknown error".into()
    } else {
        // SAFETY: `e` is non-NULL here, and dlerror's strings are NUL-terminated.
        unsafe { CStr::from_ptr(e) }.to_string_lossy().into_owned()
    }
}

/// # Safety
/// `lib` is a live `dlopen` handle; the symbol, if present, has type `F`.
unsafe fn symbol<F: Copy>(lib: *mut c_void, name: &CStr) -> Result<F, String> {
    // SAFETY: the caller's contract.
    let p = unsafe { libc::dlsym(lib, name.as_ptr()) };
    if p.is_null() {
        return Err(format!("symbol {} is not exported", name.to_string_lossy()));
    }
    assert_eq!(std::mem::size_of::<F>(), std::mem::size_of::<*mut c_void>());
    // SAFETY: F is a function pointer type of the symbol (the caller's contract).
    Ok(unsafe { std::mem::transmute_copy(&p) })
}

fn status(what: &str, s: c_int, log: &Log) -> Result<(), String> {
    if s == abi::OK {
        Ok(())
    } else {
        let said: Vec<String> = log.records().into_iter().map(|r| r.message).collect();
        Err(format!("{what} returned {s}; logged: {said:?}"))
    }
}

type Fmi2Instantiate = unsafe extern "C" fn(
    *const std::ffi::c_char,
    c_int,
    *const std::ffi::c_char,
    *const std::ffi::c_char,
    *const Callbacks,
    c_int,
    c_int,
) -> *mut c_void;
type Fmi2Setup = unsafe extern "C" fn(*mut c_void, c_int, f64, f64, c_int, f64) -> c_int;
type Fmi2Call = unsafe extern "C" fn(*mut c_void) -> c_int;
type Fmi2DoStep = unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> c_int;
type Fmi2Free = unsafe extern "C" fn(*mut c_void);

/// One FMI 2 instance's life, with the memory callbacks a C master passes (the C unit
/// allocates through them).
///
/// # Safety
/// `lib` is a live handle of an FMI 2.0 library.
unsafe fn life_fmi2(lib: *mut c_void, name: &CStr, guid: &CStr) -> Result<(), String> {
    // SAFETY: each symbol is the FMI 2.0 function of that name (the caller's contract).
    let (instantiate, setup, enter, exit, do_step, terminate, free) = unsafe {
        (
            symbol::<Fmi2Instantiate>(lib, c"fmi2Instantiate")?,
            symbol::<Fmi2Setup>(lib, c"fmi2SetupExperiment")?,
            symbol::<Fmi2Call>(lib, c"fmi2EnterInitializationMode")?,
            symbol::<Fmi2Call>(lib, c"fmi2ExitInitializationMode")?,
            symbol::<Fmi2DoStep>(lib, c"fmi2DoStep")?,
            symbol::<Fmi2Call>(lib, c"fmi2Terminate")?,
            symbol::<Fmi2Free>(lib, c"fmi2FreeInstance")?,
        )
    };
    let log = Log::new();
    // Kept until after fmi2FreeInstance: a unit may keep the pointer (the C unit does).
    let callbacks = Box::new(Callbacks {
        allocate_memory: libc::calloc as *const c_void,
        free_memory: libc::free as *const c_void,
        ..*log.callbacks()
    });
    // SAFETY: valid strings and a callback struct and log that outlive the instance.
    let c = unsafe {
        instantiate(
            name.as_ptr(),
            abi::CO_SIMULATION,
            guid.as_ptr(),
            ptr::null(),
            &*callbacks,
            0,
            1,
        )
    };
    if c.is_null() {
        return Err(format!(
            "fmi2Instantiate returned NULL; logged: {:?}",
            log.records()
        ));
    }
    // SAFETY: `c` is a live instance of this library; scalar arguments only.
    let life = unsafe {
        status("fmi2SetupExperiment", setup(c, 0, 0.0, 0.0, 0, 0.0), &log)
            .and_then(|_| status("fmi2EnterInitializationMode", enter(c), &log))
            .and_then(|_| status("fmi2ExitInitializationMode", exit(c), &log))
            .and_then(|_| status("fmi2DoStep", do_step(c, 0.0, 0.02, 1), &log))
            .and_then(|_| status("fmi2Terminate", terminate(c), &log))
    };
    // SAFETY: freed once, whatever happened before.
    unsafe { free(c) };
    drop(callbacks);
    life
}

type Fmi3Instantiate = unsafe extern "C" fn(
    *const std::ffi::c_char,
    *const std::ffi::c_char,
    *const std::ffi::c_char,
    abi3::Boolean,
    abi3::Boolean,
    abi3::Boolean,
    abi3::Boolean,
    *const u32,
    usize,
    *mut c_void,
    abi3::LogMessage,
    *const c_void,
) -> *mut c_void;
type Fmi3Enter =
    unsafe extern "C" fn(*mut c_void, abi3::Boolean, f64, f64, abi3::Boolean, f64) -> c_int;
type Fmi3Call = unsafe extern "C" fn(*mut c_void) -> c_int;
type Fmi3DoStep = unsafe extern "C" fn(
    *mut c_void,
    f64,
    f64,
    abi3::Boolean,
    *mut abi3::Boolean,
    *mut abi3::Boolean,
    *mut abi3::Boolean,
    *mut f64,
) -> c_int;
type Fmi3Free = unsafe extern "C" fn(*mut c_void);

/// One FMI 3 Co-Simulation instance's life.
///
/// # Safety
/// `lib` is a live handle of an FMI 3.0 library.
unsafe fn life_fmi3(lib: *mut c_void, name: &CStr, token: &CStr) -> Result<(), String> {
    // SAFETY: each symbol is the FMI 3.0 function of that name (the caller's contract).
    let (instantiate, enter, exit, do_step, terminate, free) = unsafe {
        (
            symbol::<Fmi3Instantiate>(lib, c"fmi3InstantiateCoSimulation")?,
            symbol::<Fmi3Enter>(lib, c"fmi3EnterInitializationMode")?,
            symbol::<Fmi3Call>(lib, c"fmi3ExitInitializationMode")?,
            symbol::<Fmi3DoStep>(lib, c"fmi3DoStep")?,
            symbol::<Fmi3Call>(lib, c"fmi3Terminate")?,
            symbol::<Fmi3Free>(lib, c"fmi3FreeInstance")?,
        )
    };
    let log = Log::new();
    let env = &*log as *const Log as *mut c_void;
    // SAFETY: valid strings, a logger that records into `log`, which outlives the instance.
    let c = unsafe {
        instantiate(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            0,
            1,
            0,
            0,
            ptr::null(),
            0,
            env,
            abi3::record_logger(),
            ptr::null(),
        )
    };
    if c.is_null() {
        return Err(format!(
            "fmi3InstantiateCoSimulation returned NULL; logged: {:?}",
            log.records()
        ));
    }
    let (mut event, mut terminate_asked, mut early, mut last) = (0, 0, 0, f64::NAN);
    // SAFETY: `c` is a live instance of this library; valid out pointers.
    let life = unsafe {
        status(
            "fmi3EnterInitializationMode",
            enter(c, 0, 0.0, 0.0, 0, 0.0),
            &log,
        )
        .and_then(|_| status("fmi3ExitInitializationMode", exit(c), &log))
        .and_then(|_| {
            let s = do_step(
                c,
                0.0,
                0.02,
                1,
                &mut event,
                &mut terminate_asked,
                &mut early,
                &mut last,
            );
            status("fmi3DoStep", s, &log)
        })
        .and_then(|_| status("fmi3Terminate", terminate(c), &log))
    };
    // SAFETY: freed once, whatever happened before.
    unsafe { free(c) };
    life
}

/// Outcome of [`cycles`] for one subject.
#[derive(Clone, Debug)]
pub struct UnloadReport {
    /// What was loaded.
    pub subject: Subject,
    /// Cycles measured (after the warm-up).
    pub cycles: usize,
    /// RSS after the warm-up, kB.
    pub rss_before_kb: u64,
    /// RSS at the end, kB.
    pub rss_after_kb: u64,
    /// Seconds for the measured cycles.
    pub seconds: f64,
}

impl UnloadReport {
    /// Resident growth per measured cycle, kB (negative: it shrank).
    pub fn growth_per_cycle_kb(&self) -> f64 {
        (self.rss_after_kb as f64 - self.rss_before_kb as f64) / self.cycles.max(1) as f64
    }

    /// The line a child prints: `UNLOAD <subject> <cycles> <before> <after> <seconds>`.
    pub fn line(&self) -> String {
        format!(
            "UNLOAD {} {} {} {} {}",
            self.subject.name(),
            self.cycles,
            self.rss_before_kb,
            self.rss_after_kb,
            self.seconds
        )
    }

    /// The report in a child's output (see [`UnloadReport::line`]).
    pub fn parse(text: &str) -> Option<UnloadReport> {
        let rest = text.lines().find_map(|l| {
            let k = l.find("UNLOAD ")?;
            Some(&l[k + "UNLOAD ".len()..])
        })?;
        let mut w = rest.split_whitespace();
        Some(UnloadReport {
            subject: Subject::from_name(w.next()?).ok()?,
            cycles: w.next()?.parse().ok()?,
            rss_before_kb: w.next()?.parse().ok()?,
            rss_after_kb: w.next()?.parse().ok()?,
            seconds: w.next()?.parse().ok()?,
        })
    }
}

/// `warmup` cycles, then RSS, then `n` cycles, then RSS (in this process: run it in a child
/// of its own per subject).
pub fn cycles(subject: Subject, warmup: usize, n: usize) -> Result<UnloadReport, String> {
    let library = Library::prepare(subject)?;
    for k in 0..warmup {
        library.cycle(k)?;
    }
    let before = rss_kb();
    let t = Instant::now();
    for k in 0..n {
        library.cycle(warmup + k)?;
    }
    Ok(UnloadReport {
        subject,
        cycles: n,
        rss_before_kb: before,
        rss_after_kb: rss_kb(),
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// Cycles per library in RELIABILITY.md (`cargo xtask reliability`).
pub const FULL_CYCLES: usize = 10_000;

/// Warm-up cycles before the first RSS sample (the allocator's and the loader's first-use
/// growth).
pub const WARMUP: usize = 50;

/// What one cycle may cost beyond the C baseline's growth per cycle, kB (issue 28's target).
pub const ALLOWANCE_KB: f64 = 0.5;

/// Run `child(subject)` (a command that prints [`UnloadReport::line`]) for every subject and
/// read the reports.
pub fn measure_in_children(
    mut child: impl FnMut(Subject) -> Command,
) -> Result<Vec<UnloadReport>, String> {
    Subject::all()
        .into_iter()
        .map(|s| {
            let out = child(s)
                .output()
                .map_err(|e| format!("{}: {e}", s.name()))?;
            let text = String::from_utf8_lossy(&out.stdout);
            match UnloadReport::parse(&text) {
                Some(r) if out.status.success() => Ok(r),
                _ => Err(format!(
                    "{} load/unload child failed ({}): {text}\n{}",
                    s.name(),
                    out.status,
                    String::from_utf8_lossy(&out.stderr)
                )),
            }
        })
        .collect()
}

/// The subjects whose growth per cycle exceeds the C baseline's by more than
/// [`ALLOWANCE_KB`], with their growth (kB per cycle); `Err` without a baseline report.
pub fn over_baseline(reports: &[UnloadReport]) -> Result<Vec<(Subject, f64)>, String> {
    let baseline = reports
        .iter()
        .find(|r| r.subject == Subject::CBaseline)
        .ok_or("no C baseline among the reports")?
        .growth_per_cycle_kb();
    Ok(reports
        .iter()
        .filter(|r| r.subject != Subject::CBaseline)
        .filter(|r| r.growth_per_cycle_kb() > baseline.max(0.0) + ALLOWANCE_KB)
        .map(|r| (r.subject, r.growth_per_cycle_kb()))
        .collect())
}

/// The table of RELIABILITY.md's load/unload section.
pub fn table(reports: &[UnloadReport]) -> String {
    let mut md = String::from(
        "| library | cycles | RSS before → after | growth per cycle | time |\n|---|---|---|---|---|\n",
    );
    for r in reports {
        let what = match r.subject {
            Subject::CBaseline => "C test unit (host baseline)".to_string(),
            Subject::Unit { id, version } => format!("`{id}` {}", version.name()),
        };
        md.push_str(&format!(
            "| {what} | {} | {} kB → {} kB | {:+.3} kB | {:.1} s |\n",
            r.cycles,
            r.rss_before_kb,
            r.rss_after_kb,
            r.growth_per_cycle_kb(),
            r.seconds
        ));
    }
    md
}

/// RELIABILITY.md's section on load/unload cycles.
pub fn section(reports: &[UnloadReport]) -> String {
    format!(
        "\n## Load/unload cycles\n\nA host that loads a unit's library for every run (fmpy's \
         sweep: `simulate_fmu` extracts, loads, instantiates, initialises, steps, terminates, frees \
         and unloads, each run) through `reliability unload-cycles`: each cycle `dlopen`s the \
         library, runs one instance through that life (one step of 0.02 s), `dlclose`s it and \
         checks that the library is unmapped (`RTLD_NOLOAD`), {WARMUP} warm-up cycles before the \
         first resident-size sample, each library in a process of its own. The C test unit of the \
         runner's tests is the host's own cost per cycle; every unit must stay within it + \
         {ALLOWANCE_KB} kB per cycle (`reliability/src/unload.rs`; `cargo test -p reliability` runs \
         1,000 cycles per library; the valgrind run's driver includes 3 cycles of each).\n\n{}",
        table(reports)
    )
}
