//! The code the compiler tests compile: every committed file of `plc-out/`
//! and a matrix of generated variants.
//!
//! The matrix covers each realization and size (dense orders 1, 2, 3, 8 and
//! the paper's 28; modal with exactly one real mode, exactly one complex
//! pair, one of each, two of each, order 8 and order 28) in each code form
//! (FOR loops, unrolled with VAR CONSTANT, unrolled with literals) in both
//! element types where the form has loops that shrink at low order, and
//! cycles through the combinations of anti-windup (B_s ≠ 0, or B_s = 0 as
//! the plain controller has it), interface (standard, PLC Coder) and reset
//! (zero, bumpless) so that consecutive variants take complementary ones:
//! every shape meets each level of each of the three. Every other pair of
//! variants drives the valve through a dead-band compensation (the
//! embedded valve's d and ramp), which also meets each level of the three.

use std::path::{Path, PathBuf};

use muplc::antiwindup::DiscreteController;
use muplc::codegen::{
    CodegenOptions, CoefficientStorage, ElementType, GenerationMeta, Interface, LoopStyle,
    PlantInterface, PrefilterOptions, ResetMode, fixtures, generate, plc_out,
};
use muplc::pipeline::ControllerFile;

/// One block to compile: its controller, options and ST text.
#[derive(Debug, Clone)]
pub struct Variant {
    pub name: String,
    pub controller: DiscreteController,
    /// The actuator side (dead-band compensation or none).
    pub plant: PlantInterface,
    pub options: CodegenOptions,
    pub st_source: String,
    /// The PLCopen XML of the same block (for the schema test).
    pub xml: Option<String>,
}

fn repository() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.st` file in `plc-out/<dir>/`, with the controller and options
/// it was generated from: the `.json` beside it (what `muplc verify`
/// reads), or for `plc-out/test_controller/` codegen's fixed job.
pub fn committed() -> Vec<Variant> {
    let root = repository().join("plc-out");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .map(|entry| entry.expect("directory entry").path())
        .filter(|path| path.is_dir())
        .collect();
    dirs.sort();
    let job = plc_out::test_controller_job();
    let mut variants = Vec::new();
    for dir in dirs {
        let dir_name = dir
            .file_name()
            .expect("name")
            .to_string_lossy()
            .into_owned();
        let mut st_files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|entry| entry.expect("directory entry").path())
            .filter(|path| path.extension().is_some_and(|e| e == "st"))
            .collect();
        st_files.sort();
        for st in st_files {
            let st_source =
                std::fs::read_to_string(&st).unwrap_or_else(|e| panic!("{}: {e}", st.display()));
            let json = st.with_extension("json");
            let (controller, plant, options) = if json.is_file() {
                let text = std::fs::read_to_string(&json)
                    .unwrap_or_else(|e| panic!("{}: {e}", json.display()));
                let file: ControllerFile = serde_json::from_str(&text)
                    .unwrap_or_else(|e| panic!("{}: {e}", json.display()));
                (file.controller, file.plant_interface, file.config.codegen)
            } else if dir_name == job.directory {
                (job.controller.clone(), job.plant, job.options.clone())
            } else {
                panic!(
                    "{}: no {} beside it and not codegen's test controller: \
                     the compiler test cannot know its controller",
                    st.display(),
                    json.display()
                );
            };
            let xml_path = st.with_extension("xml");
            variants.push(Variant {
                name: format!(
                    "plc-out/{dir_name}/{}",
                    st.file_name().expect("name").to_string_lossy()
                ),
                controller,
                plant,
                options,
                st_source,
                xml: std::fs::read_to_string(&xml_path).ok(),
            });
        }
    }
    variants
}

/// (anti-windup, PLC Coder interface, bumpless reset), ordered so that
/// consecutive entries are complements.
const COMBINATIONS: [(bool, bool, bool); 8] = [
    (true, false, false),
    (false, true, true),
    (true, true, false),
    (false, false, true),
    (true, false, true),
    (false, true, false),
    (true, true, true),
    (false, false, false),
];

#[derive(Clone, Copy)]
enum Form {
    Loops,
    Unrolled,
    Literals,
}

type FormAndType = (Form, ElementType);

fn meta(name: &str) -> GenerationMeta {
    GenerationMeta {
        generator_version: env!("CARGO_PKG_VERSION").to_string(),
        config_hash: "0".to_string(),
        source_description: format!("compiler test variant {name}"),
        design_warning: String::new(),
    }
}

/// The generated matrix (see the module documentation).
pub fn matrix() -> Vec<Variant> {
    use ElementType::{Lreal, Real};
    use Form::{Literals, Loops, Unrolled};
    let shapes: Vec<(&str, DiscreteController, Vec<FormAndType>)> = vec![
        // The orders where loops shrink to one pass: every form, loops in
        // both element types.
        (
            "dense1",
            fixtures::dense_stable(1, 101),
            vec![
                (Loops, Real),
                (Loops, Lreal),
                (Unrolled, Real),
                (Literals, Lreal),
            ],
        ),
        (
            "dense2",
            fixtures::dense_stable(2, 102),
            vec![
                (Loops, Real),
                (Loops, Lreal),
                (Unrolled, Lreal),
                (Literals, Real),
            ],
        ),
        (
            "real1",
            fixtures::modal(&[1], 103),
            vec![
                (Loops, Real),
                (Loops, Lreal),
                (Unrolled, Real),
                (Literals, Lreal),
            ],
        ),
        (
            "pair1",
            fixtures::modal(&[2], 104),
            vec![
                (Loops, Real),
                (Loops, Lreal),
                (Unrolled, Lreal),
                (Literals, Real),
            ],
        ),
        (
            "real1_pair1",
            fixtures::modal(&[2, 1], 105),
            vec![
                (Loops, Real),
                (Loops, Lreal),
                (Unrolled, Real),
                (Literals, Lreal),
            ],
        ),
        // Just above: two-pass loops.
        (
            "dense3",
            fixtures::dense_stable(3, 106),
            vec![(Loops, Real), (Loops, Lreal), (Unrolled, Real)],
        ),
        (
            "reals2_pairs2",
            fixtures::modal(&[1, 2, 1, 2], 107),
            vec![(Loops, Real), (Loops, Lreal), (Literals, Real)],
        ),
        // Representative and paper orders.
        (
            "dense8",
            fixtures::dense_stable(8, 108),
            vec![(Loops, Real), (Unrolled, Lreal), (Literals, Real)],
        ),
        (
            "modal8",
            fixtures::modal(&[1, 2, 2, 1, 2], 109),
            vec![(Loops, Lreal), (Unrolled, Real), (Literals, Lreal)],
        ),
        (
            "dense28",
            fixtures::paper_order_dense(110),
            vec![(Loops, Real), (Literals, Lreal)],
        ),
        (
            "modal28",
            fixtures::paper_order_modal(111),
            vec![(Loops, Real), (Unrolled, Lreal)],
        ),
    ];
    let mut variants = Vec::new();
    let mut combination = 0;
    for (shape, controller, forms) in shapes {
        for (form, element_type) in forms {
            let (anti_windup, plc_coder, bumpless) = COMBINATIONS[combination % COMBINATIONS.len()];
            let compensated = (combination / 2) % 2 == 1;
            // Every third variant filters its reference (a time constant
            // of 3 Ts).
            let prefiltered = combination % 3 == 1;
            combination += 1;
            let plant = if compensated {
                fixtures::valve_compensation()
            } else {
                PlantInterface::default()
            };
            let mut controller = controller.clone();
            if !anti_windup {
                // The plain controller ignores the applied control.
                controller.b_saturated.fill(0.0);
            }
            let (loops, coefficients) = match form {
                Form::Loops => (LoopStyle::Loops, CoefficientStorage::VarConstant),
                Form::Unrolled => (LoopStyle::Unrolled, CoefficientStorage::VarConstant),
                Form::Literals => (LoopStyle::Unrolled, CoefficientStorage::Literals),
            };
            let options = CodegenOptions {
                element_type,
                loops,
                interface: if plc_coder {
                    Interface::PlcCoder
                } else {
                    Interface::Standard
                },
                coefficients,
                reset: if bumpless {
                    ResetMode::Bumpless
                } else {
                    ResetMode::Zero
                },
                prefilter: if prefiltered {
                    PrefilterOptions::first_order(3.0 * controller.ts)
                } else {
                    PrefilterOptions::default()
                },
                ..CodegenOptions::default()
            };
            let name = format!(
                "{shape}_{}_{}_{}_{}_{}{}{}",
                element_type.iec_name().to_ascii_lowercase(),
                match form {
                    Form::Loops => "loops",
                    Form::Unrolled => "unrolled",
                    Form::Literals => "literals",
                },
                if anti_windup { "aw" } else { "plain" },
                if plc_coder { "plccoder" } else { "standard" },
                if bumpless { "bumpless" } else { "zero" },
                if compensated { "_comp" } else { "" },
                if prefiltered { "_pf" } else { "" },
            );
            let code = generate(&controller, &plant, &options, &meta(&name))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            variants.push(Variant {
                name,
                controller,
                plant,
                options,
                st_source: code.st_source,
                xml: Some(code.plcopen_xml),
            });
        }
    }
    variants
}
