//! Code generation, the interpreted generated block and one
//! software-in-the-loop run.
//!
//! - `generate`: rendering the `.st` and `.xml` files of a dense controller.
//! - `interpreted_call`: one call of the generated REAL block in the
//!   embedded interpreter (FB calls per second = 1 / time), orders 8, 16
//!   and 28, loop and unrolled forms.
//! - `software_in_the_loop_10000`: 10 000 samples of the interpreted block
//!   closing the loop around the embedded spool valve (the plant simulation
//!   included).

use divan::Bencher;
use muplc::codegen::{
    CodegenOptions, GenerationMeta, LoopStyle, PlantInterface, fixtures, generate,
};
use muplc::plant::{
    SimulationOptions, SpoolValve, SpoolValveParams, band_limited_random_reference, run_closed_loop,
};
use muplc::st::{Limits, Program, Value};
use muplc::verify::InterpretedLoopController;

fn main() {
    divan::main();
}

fn meta() -> GenerationMeta {
    GenerationMeta {
        generator_version: "bench".to_string(),
        config_hash: "00".to_string(),
        source_description: "benchmark fixture".to_string(),
        design_warning: String::new(),
    }
}

fn options(loops: LoopStyle) -> CodegenOptions {
    CodegenOptions {
        loops,
        ..CodegenOptions::default()
    }
}

#[divan::bench(args = [8, 16, 28])]
fn generate_dense(bencher: Bencher, n: usize) {
    let k = fixtures::dense_stable(n, 1);
    let o = CodegenOptions::default();
    bencher.bench(|| generate(&k, &PlantInterface::default(), &o, &meta()).expect("generates"));
}

fn interpreted(bencher: Bencher, n: usize, loops: LoopStyle) {
    let k = fixtures::dense_stable(n, 1);
    let o = options(loops);
    let code = generate(&k, &PlantInterface::default(), &o, &meta()).expect("generates");
    let program = Program::compile(&code.st_source).expect("compiles");
    let mut instance = program.instantiate(&o.fb_name).expect("instance");
    for (name, value) in [
        ("r", Value::Real(0.5)),
        ("y", Value::Real(0.1)),
        ("u_sat", Value::Real(0.2)),
        ("reset", Value::Bool(false)),
        ("enable", Value::Bool(true)),
    ] {
        instance.set_input(name, value).expect("input");
    }
    let limits = Limits::default();
    instance.call(&limits).expect("first call");
    bencher.bench_local(|| instance.call(&limits).expect("call"));
}

#[divan::bench(args = [8, 16, 28])]
fn interpreted_call_loops(bencher: Bencher, n: usize) {
    interpreted(bencher, n, LoopStyle::Loops);
}

#[divan::bench(args = [8, 16, 28])]
fn interpreted_call_unrolled(bencher: Bencher, n: usize) {
    interpreted(bencher, n, LoopStyle::Unrolled);
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn software_in_the_loop_10000(bencher: Bencher) {
    let k = fixtures::spool_valve_pi();
    let o = CodegenOptions::default();
    let code = generate(&k, &PlantInterface::default(), &o, &meta()).expect("generates");
    let program = Program::compile(&code.st_source).expect("compiles");
    let reference = band_limited_random_reference(2.0, 0.5, 100.0, k.ts, 7).expect("reference");
    bencher.bench_local(|| {
        let mut plant = SpoolValve::new(SpoolValveParams::default(), SimulationOptions::default())
            .expect("plant");
        let mut controller =
            InterpretedLoopController::new(&program, &code.st_source, &o).expect("instance");
        run_closed_loop(&mut plant, &mut controller, &reference, k.u_min, k.u_max).expect("runs")
    });
}
