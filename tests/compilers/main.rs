//! The generated code through third-party compilers.
//!
//! Every committed `.st` file of `plc-out/` and a matrix of generated
//! variants (`variants.rs`) is compiled by matiec's `iec2c` (the
//! IEC 61131-3 → C compiler behind Beremiz and OpenPLC) and the C by gcc,
//! and run over a fixed input sequence (`scenario.rs`) by a C
//! harness this test writes (`harness.rs`). The outputs and
//! states of every call are compared with the Rust reference by the same
//! comparison as `muplc verify` (`verify::run_calls_against_reference`),
//! and must have the same bits — for REAL and for LREAL — on
//!
//! - x86-64: `gcc -O2 -ffp-contract=off -mfpmath=sse`;
//! - 32-bit ARM hard-float (close to a PLC such as the MC012-022):
//!   `arm-linux-gnueabihf-gcc -O2 -ffp-contract=off -static`, run under
//!   `qemu-arm`.
//!
//! A third build with FMA contraction allowed (`-march=haswell
//! -ffp-contract=fast`) shows the rounding assumption that the generated
//! header states: it prints how many samples differ from the reference and
//! does not fail. A second test validates every PLCopen XML file against
//! the TC6 v2.01 schema with `xmllint`.
//!
//! Tools come from the environment only (`tools.rs`); a missing
//! one skips its part with a message, or fails the test under
//! `MUPLC_REQUIRE_EXTERNAL_TOOLS=1`, which `.ci/run` sets.

mod blocks;
mod harness;
mod scenario;
mod tools;
mod variants;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use muplc::codegen::ir::ControllerIr;
use muplc::codegen::reference::{Element, ReferenceController};
use muplc::codegen::{ElementType, Interface, LoopStyle};
use muplc::verify::{VerifyReport, run_calls_against_reference};

use harness::{Block, Call, States};
use tools::{Cross, FmaRunner, Matiec, say};
use variants::Variant;

/// Flags of the strict native build (x86-64 here): one rounding per
/// operation, SSE rather than x87 arithmetic.
const X86_FLAGS: &[&str] = if cfg!(target_arch = "x86_64") {
    &["-O2", "-ffp-contract=off", "-mfpmath=sse"]
} else {
    &["-O2", "-ffp-contract=off"]
};
/// Flags of the ARM build (hard-float is the toolchain's default ABI).
const ARM_FLAGS: &[&str] = &["-O2", "-ffp-contract=off", "-static"];
/// Flags of the build that lets gcc contract a*b + c into an FMA.
const FMA_FLAGS: &[&str] = &["-O2", "-march=haswell", "-ffp-contract=fast"];

/// How a harness program runs.
#[derive(Debug, Clone)]
enum Runner {
    Native,
    Qemu(PathBuf),
    Fma(FmaRunner),
}

/// One C build of the harness: compiler, flags, how the program runs, and
/// the directory of the precompiled `prelude.h` for these flags.
#[derive(Debug, Clone)]
struct Target {
    gcc: PathBuf,
    flags: &'static [&'static str],
    runner: Runner,
    pch: Option<PathBuf>,
}

impl Target {
    fn new(gcc: &Path, flags: &'static [&'static str], runner: Runner) -> Self {
        Target {
            gcc: gcc.to_path_buf(),
            flags,
            runner,
            pch: None,
        }
    }

    fn command(&self, program: &Path) -> Command {
        match &self.runner {
            Runner::Native => Command::new(program),
            Runner::Qemu(qemu) => {
                let mut command = Command::new(qemu);
                command.arg(program);
                command
            }
            Runner::Fma(fma) => fma.command(program),
        }
    }

    /// Precompiles `prelude.h` with this target's flags into `dir`.
    fn precompile(&mut self, matiec: &Matiec, dir: &Path) -> Result<(), String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let header = dir.join("prelude.h");
        std::fs::write(&header, harness::PRELUDE).map_err(|e| e.to_string())?;
        tools::run(
            Command::new(&self.gcc)
                .args(self.flags)
                .arg("-w")
                .arg("-I")
                .arg(matiec.c_include())
                .arg("-x")
                .arg("c-header")
                .arg(&header)
                .arg("-o")
                .arg(dir.join("prelude.h.gch")),
        )?;
        self.pch = Some(dir.to_path_buf());
        Ok(())
    }
}

/// The tools of the compile-and-run test; the optional targets are `None`
/// (with the reason printed) where their tools are missing.
struct Toolchain {
    matiec: Matiec,
    x86: Target,
    arm: Option<Target>,
    fma: Option<(Target, FmaRunner)>,
}

impl Toolchain {
    /// The tools, or `None` after the skip message if matiec or gcc is
    /// missing (a panic under `MUPLC_REQUIRE_EXTERNAL_TOOLS=1`).
    fn find(what: &str) -> Option<Self> {
        let matiec = match Matiec::find() {
            Ok(m) => m,
            Err(why) => {
                tools::missing(what, &why);
                return None;
            }
        };
        let Some(gcc) = tools::on_path("gcc") else {
            tools::missing(what, "`gcc` is not on PATH");
            return None;
        };
        Some(Toolchain {
            matiec,
            x86: Target::new(&gcc, X86_FLAGS, Runner::Native),
            arm: None,
            fma: None,
        })
    }

    /// Adds the ARM and FMA targets where their tools exist.
    fn with_targets(mut self) -> Self {
        match tools::arm() {
            Ok(Cross { gcc, emulator }) => {
                self.arm = Some(Target::new(&gcc, ARM_FLAGS, Runner::Qemu(emulator)));
            }
            Err(why) => tools::missing("the 32-bit ARM run of the matiec harness", &why),
        }
        match tools::fma_runner() {
            Ok(runner) => {
                let target = Target::new(&self.x86.gcc, FMA_FLAGS, Runner::Fma(runner.clone()));
                self.fma = Some((target, runner));
            }
            Err(why) => tools::missing("the FMA-contraction build of the matiec harness", &why),
        }
        self
    }

    /// Precompiles the prelude for every target, side by side.
    fn precompile(&mut self, root: &Path) -> Result<(), String> {
        let matiec = &self.matiec;
        let mut targets: Vec<(&str, &mut Target)> = vec![("x86", &mut self.x86)];
        if let Some(arm) = self.arm.as_mut() {
            targets.push(("arm", arm));
        }
        if let Some((fma, _)) = self.fma.as_mut() {
            targets.push(("fma", fma));
        }
        std::thread::scope(|scope| {
            let handles: Vec<_> = targets
                .into_iter()
                .map(|(name, target)| {
                    let dir = root.join(format!("pch-{name}"));
                    scope.spawn(move || target.precompile(matiec, &dir))
                })
                .collect();
            handles
                .into_iter()
                .try_for_each(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
        })
    }
}

/// What one variant gave on each target.
struct Outcome {
    name: String,
    element_type: ElementType,
    plc_coder: bool,
    samples: usize,
    x86: VerifyReport,
    arm: Option<VerifyReport>,
    /// Samples (calls) where any value of the FMA build differs from the
    /// reference.
    fma_differing: Option<usize>,
}

/// `iec2c` on `st_file`, writing into `out`.
fn matiec_compile(matiec: &Matiec, st_file: &Path, out: &Path) -> Result<(), String> {
    tools::run(
        Command::new(&matiec.iec2c)
            .arg("-I")
            .arg(&matiec.lib)
            .arg("-T")
            .arg(out)
            .arg(st_file),
    )
    .map(drop)
}

/// Compiles `out/harness.c` for `target` into `out/<program>`.
fn c_compile(
    target: &Target,
    matiec: &Matiec,
    out: &Path,
    program: &str,
) -> Result<PathBuf, String> {
    let binary = out.join(program);
    let mut command = Command::new(&target.gcc);
    command.args(target.flags);
    // matiec's headers warn a lot (unused functions, braces).
    command.arg("-w");
    if let Some(pch) = &target.pch {
        command.arg("-I").arg(pch);
    }
    tools::run(
        command
            .arg("-I")
            .arg(out)
            .arg("-I")
            .arg(matiec.c_include())
            .arg(out.join("harness.c"))
            .arg("-o")
            .arg(&binary)
            .arg("-lm"),
    )?;
    Ok(binary)
}

/// Runs a harness program and reads its values.
fn execute(
    command: &mut Command,
    block: &Block<'_>,
    calls: usize,
) -> Result<Vec<Vec<f64>>, String> {
    let output = tools::run(command)?;
    harness::parse(&String::from_utf8_lossy(&output.stdout), block, calls)
}

/// The verification's comparison of a program's values with the reference.
fn compare<T: Element>(
    ir: &ControllerIr,
    variant: &Variant,
    scenario: &[muplc::verify::ScenarioCall],
    calls: &[Call],
    values: &[Vec<f64>],
) -> Result<VerifyReport, String> {
    let mut replay = blocks::Replay::new(calls, values, ir.order());
    let report = run_calls_against_reference::<T>(&mut replay, ir, &variant.controller, scenario)
        .map_err(|e| e.to_string())?;
    if let Some(k) = replay.input_mismatch {
        return Err(format!(
            "the comparison fed other inputs than recorded at call {k}"
        ));
    }
    Ok(report)
}

/// Compiles and runs one variant on every target of `toolchain`.
fn check_variant<T: Element>(
    toolchain: &Toolchain,
    variant: &Variant,
    dir: &Path,
) -> Result<Outcome, String> {
    let ir = ControllerIr::build(&variant.controller, &variant.plant, &variant.options)
        .map_err(|e| e.to_string())?;
    let plc_coder = variant.options.interface == Interface::PlcCoder;
    let scenario = scenario::calls(plc_coder);
    let reference = ReferenceController::<T>::new(&ir).map_err(|e| e.to_string())?;
    let mut recorder = blocks::Recorder::new(reference);
    run_calls_against_reference::<T>(&mut recorder, &ir, &variant.controller, &scenario)
        .map_err(|e| e.to_string())?;
    let block = Block {
        fb_name: &variant.options.fb_name,
        element_type: T::TYPE,
        plc_coder,
        states: match variant.options.loops {
            LoopStyle::Loops => States::Array,
            LoopStyle::Unrolled => States::Scalars,
        },
        order: ir.order(),
        prefilter: ir.prefilter().is_some(),
    };

    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let st_file = dir.join("block.st");
    std::fs::write(&st_file, &variant.st_source).map_err(|e| e.to_string())?;
    matiec_compile(&toolchain.matiec, &st_file, dir)?;
    std::fs::write(
        dir.join("harness.c"),
        harness::source(&block, &recorder.calls),
    )
    .map_err(|e| e.to_string())?;
    // Found here when the target has no precompiled one.
    std::fs::write(dir.join("prelude.h"), harness::PRELUDE).map_err(|e| e.to_string())?;
    let run = |target: &Target, program: &str| -> Result<Vec<Vec<f64>>, String> {
        let binary = c_compile(target, &toolchain.matiec, dir, program)?;
        execute(&mut target.command(&binary), &block, scenario.len())
    };

    let values = run(&toolchain.x86, "x86")?;
    let x86 = compare::<T>(&ir, variant, &scenario, &recorder.calls, &values)?;

    let arm = match &toolchain.arm {
        Some(target) => {
            let values = run(target, "arm")?;
            Some(compare::<T>(
                &ir,
                variant,
                &scenario,
                &recorder.calls,
                &values,
            )?)
        }
        None => None,
    };

    let fma_differing = match &toolchain.fma {
        Some((target, _)) => {
            let values = run(target, "fma")?;
            let same = |a: &[f64], b: &[f64]| {
                a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
            };
            Some(
                values
                    .iter()
                    .zip(&recorder.values)
                    .filter(|(got, want)| !same(got, want))
                    .count(),
            )
        }
        None => None,
    };
    Ok(Outcome {
        name: variant.name.clone(),
        element_type: T::TYPE,
        plc_coder,
        samples: scenario.len(),
        x86,
        arm,
        fma_differing,
    })
}

fn check(toolchain: &Toolchain, variant: &Variant, dir: &Path) -> Result<Outcome, String> {
    match variant.options.element_type {
        ElementType::Real => check_variant::<f32>(toolchain, variant, dir),
        ElementType::Lreal => check_variant::<f64>(toolchain, variant, dir),
    }
    .map_err(|e| format!("{}: {e}", variant.name))
}

/// Runs `check` on every variant, one per core at a time.
fn check_all(
    toolchain: &Toolchain,
    variants: &[Variant],
    root: &Path,
) -> Vec<Result<Outcome, String>> {
    let workers = std::thread::available_parallelism()
        .map_or(2, usize::from)
        .min(variants.len())
        .max(1);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<Outcome, String>>>> =
        Mutex::new((0..variants.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(variant) = variants.get(k) else {
                        break;
                    };
                    let outcome = check(toolchain, variant, &root.join(format!("v{k:03}")));
                    results.lock().expect("no worker panics holding the lock")[k] = Some(outcome);
                }
            });
        }
    });
    results
        .into_inner()
        .expect("workers are done")
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err("not run".to_string())))
        .collect()
}

fn mismatch(report: &VerifyReport) -> String {
    report
        .first_mismatch
        .as_ref()
        .map_or_else(|| "no first mismatch".to_string(), ToString::to_string)
}

#[test]
fn matiec_c_is_bit_identical_to_the_reference_on_x86_64_and_arm() {
    let start = Instant::now();
    let what = "the matiec compile-and-run test";
    let Some(toolchain) = Toolchain::find(what) else {
        return;
    };
    let mut toolchain = toolchain.with_targets();
    let dir = tempfile::tempdir().expect("temporary directory");
    toolchain
        .precompile(dir.path())
        .unwrap_or_else(|e| panic!("precompiling the harness prelude: {e}"));
    let mut variants = variants::committed();
    assert!(
        variants.len() >= 3,
        "plc-out/ holds {} .st files",
        variants.len()
    );
    let committed = variants.len();
    variants.extend(variants::matrix());
    let results = check_all(&toolchain, &variants, dir.path());

    let mut failures = Vec::new();
    let mut outcomes = Vec::new();
    for result in results {
        match result {
            Ok(outcome) => outcomes.push(outcome),
            Err(e) => failures.push(e),
        }
    }
    say(&format!(
        "matiec harness: {} variants ({committed} from plc-out/), {} samples each",
        variants.len(),
        scenario::SAMPLES
    ));
    for o in &outcomes {
        let arm = o.arm.as_ref().map_or("skipped".to_string(), |r| {
            if r.bit_identical {
                "bit-identical".to_string()
            } else {
                format!("DIFFERS: {}", mismatch(r))
            }
        });
        let fma = o.fma_differing.map_or("skipped".to_string(), |n| {
            format!("{n}/{} samples differ", o.samples)
        });
        say(&format!(
            "  {:<52} x86-64 {}; ARM {arm}; FMA {fma}",
            o.name,
            if o.x86.bit_identical {
                "bit-identical".to_string()
            } else {
                format!("DIFFERS: {}", mismatch(&o.x86))
            },
        ));
        // The scenario reaches what it is meant to.
        let r = &o.x86;
        let initialized = !o.plc_coder || r.initialize_calls >= 2;
        if r.reset_calls == 0 || r.disabled_calls < 20 || r.saturated_calls < 50 || !initialized {
            failures.push(format!(
                "{}: the sequence misses an event: {:?}",
                o.name, o.x86
            ));
        }
        if !o.x86.bit_identical {
            failures.push(format!("{}: x86-64: {}", o.name, mismatch(&o.x86)));
        }
        if let Some(arm) = o.arm.as_ref().filter(|r| !r.bit_identical) {
            failures.push(format!("{}: ARM: {}", o.name, mismatch(arm)));
        }
    }
    let count = |element: ElementType, pick: &dyn Fn(&Outcome) -> bool| {
        outcomes
            .iter()
            .filter(|o| o.element_type == element && pick(o))
            .count()
    };
    for element in [ElementType::Real, ElementType::Lreal] {
        let total = count(element, &|_| true);
        let x86 = count(element, &|o| o.x86.bit_identical);
        let arm = count(element, &|o| {
            o.arm.as_ref().is_some_and(|r| r.bit_identical)
        });
        let (differing, samples) = outcomes
            .iter()
            .filter(|o| o.element_type == element)
            .filter_map(|o| o.fma_differing.map(|n| (n, o.samples)))
            .fold((0, 0), |(d, s), (n, m)| (d + n, s + m));
        let with_difference = count(element, &|o| o.fma_differing.is_some_and(|n| n > 0));
        say(&format!(
            "{element}: bit-identical to the reference: x86-64 {x86}/{total}, ARM {arm}/{total}; \
             with FMA contraction ({}) {differing} of {samples} samples differ, \
             in {with_difference} of {total} variants",
            toolchain
                .fma
                .as_ref()
                .map_or("not run", |(_, runner)| runner.describe())
        ));
    }
    say(&format!(
        "matiec harness: {:.1} s",
        start.elapsed().as_secs_f64()
    ));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The harness can fail: a coefficient off by a few ulps in the ST text is
/// found on the first calls that use it.
#[test]
fn a_corrupted_coefficient_is_found_by_the_compiled_harness() {
    let Some(toolchain) = Toolchain::find("the matiec negative test (corrupted coefficient)")
    else {
        return;
    };
    let mut variant = variants::matrix()
        .into_iter()
        .find(|v| v.name.starts_with("dense3_real_loops"))
        .expect("dense3 REAL loops variant");
    // The sixth decimal of A[1, 1]: a few hundred ulps of a REAL.
    let marker = "A : ARRAY[1..3, 1..3] OF REAL := [";
    let start = variant.st_source.find(marker).expect("A declaration") + marker.len();
    let point = start + variant.st_source[start..].find('.').expect("a literal");
    let mut bytes = variant.st_source.into_bytes();
    bytes[point + 6] = if bytes[point + 6] == b'9' {
        b'8'
    } else {
        bytes[point + 6] + 1
    };
    variant.st_source = String::from_utf8(bytes).expect("ASCII");
    let dir = tempfile::tempdir().expect("temporary directory");
    let outcome = check(&toolchain, &variant, dir.path()).unwrap_or_else(|e| panic!("{e}"));
    assert!(!outcome.x86.bit_identical, "a corrupted coefficient passed");
    let first = outcome.x86.first_mismatch.expect("located");
    assert!(first.sample < 50, "found late: {first}");
}

/// Why the generator never writes a one-pass FOR loop: this matiec runs
/// `FOR i := 1 TO 1` zero times. The order-1 block with its state copy
/// written back as such a loop (valid IEC, and the embedded interpreter
/// verifies it) is wrong under matiec from the first update on. If this
/// fails, matiec has been fixed and the rule in `templates/counted_loop.st`
/// could be revisited.
#[test]
fn matiec_runs_a_one_pass_for_loop_zero_times() {
    let Some(toolchain) = Toolchain::find("the matiec one-pass FOR test") else {
        return;
    };
    let mut variant = variants::matrix()
        .into_iter()
        .find(|v| v.name.starts_with("real1_real_loops"))
        .expect("real1 REAL loops variant");
    let copy = "x[1] := x_next[1];";
    assert!(variant.st_source.contains(copy), "{}", variant.st_source);
    variant.st_source = variant
        .st_source
        .replace(
            copy,
            "FOR i := 1 TO 1 DO\n            x[i] := x_next[i];\n        END_FOR;",
        )
        .replacen("    pending : BOOL", "    i : INT;\n    pending : BOOL", 1);
    let verified = muplc::verify::verify(
        &variant.st_source,
        &variant.controller,
        &variant.plant,
        &variant.options,
        &muplc::verify::VerifyScenario::default(),
    );
    assert!(
        verified.is_ok_and(|r| r.bit_identical),
        "the one-pass loop is correct IEC 61131-3 and must pass the interpreter"
    );
    let dir = tempfile::tempdir().expect("temporary directory");
    let outcome = check(&toolchain, &variant, dir.path()).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        !outcome.x86.bit_identical,
        "matiec ran the one-pass FOR loop correctly: it has been fixed"
    );
}

/// Every PLCopen XML file — committed and of the matrix — validates
/// against the TC6 v2.01 schema; the CODESYS namespace does not (the
/// validation can fail).
#[test]
fn plcopen_xml_validates_against_the_tc6_v201_schema() {
    let validator = match tools::SchemaValidator::find() {
        Ok(v) => v,
        Err(why) => {
            tools::missing("the PLCopen schema validation", &why);
            return;
        }
    };
    let dir = tempfile::tempdir().expect("temporary directory");
    let mut files = Vec::new();
    let mut variants = variants::committed();
    variants.extend(variants::matrix());
    for (k, v) in variants.iter().enumerate() {
        let xml = v
            .xml
            .as_ref()
            .unwrap_or_else(|| panic!("{}: no XML beside it", v.name));
        let path = dir.path().join(format!("v{k:03}.xml"));
        std::fs::write(&path, xml).expect("writing");
        files.push((v.name.clone(), path));
    }
    let output = Command::new(&validator.xmllint)
        .arg("--noout")
        .arg("--nonet")
        .arg("--schema")
        .arg(&validator.xsd)
        .args(files.iter().map(|(_, p)| p))
        .output()
        .expect("starting xmllint");
    let log = String::from_utf8_lossy(&output.stderr);
    let failed: Vec<&str> = files
        .iter()
        .filter(|(_, p)| !log.contains(&format!("{} validates", p.display())))
        .map(|(name, _)| name.as_str())
        .collect();
    assert!(
        output.status.success() && failed.is_empty(),
        "not valid against {}: {failed:?}\n{log}",
        validator.xsd.display()
    );
    say(&format!(
        "PLCopen XML: {} files valid against {}",
        files.len(),
        validator.xsd.display()
    ));

    // The CODESYS namespace is outside the v2.01 schema.
    let (_, first) = &files[0];
    let codesys = std::fs::read_to_string(first).expect("reading").replacen(
        "/xml/tc6_0201\"",
        "/xml/tc6_0200\"",
        1,
    );
    let path = dir.path().join("codesys.xml");
    std::fs::write(&path, codesys).expect("writing");
    let output = Command::new(&validator.xmllint)
        .args(["--noout", "--nonet", "--schema"])
        .arg(&validator.xsd)
        .arg(&path)
        .output()
        .expect("starting xmllint");
    assert!(
        !output.status.success(),
        "the tc6_0200 file validated: the schema check cannot fail"
    );
}
