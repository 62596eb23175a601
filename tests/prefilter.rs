//! The reference prefilter at the command line: a bad `[codegen.prefilter]`
//! is bad input (exit code 2) naming the key before any work, the section
//! round-trips through the canonical config when on, and is absent from it
//! when off (so the default config's hash, and with it every default
//! output, is that of a config without it).

use assert_cmd::Command;
use tempfile::TempDir;

fn muplc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_muplc"))
}

fn config_with(section: &str) -> (TempDir, std::path::PathBuf) {
    let dir = TempDir::new().expect("temp dir");
    let path = dir.path().join("prefilter.toml");
    std::fs::write(
        &path,
        format!("name = \"pf\"\n\n[codegen.prefilter]\n{section}"),
    )
    .expect("writes");
    (dir, path)
}

#[test]
fn bad_prefilter_sections_exit_2_naming_the_key() {
    for (section, needles) in [
        (
            "kind = \"first_order\"\ntime_constant = 0.001\n",
            &["codegen.prefilter.time_constant", "between"][..],
        ),
        (
            "kind = \"first_order\"\ntime_constant = 20.0\n",
            &["codegen.prefilter.time_constant", "between"],
        ),
        (
            "kind = \"first_order\"\ntime_constant = -0.02\n",
            &["codegen.prefilter.time_constant", "positive"],
        ),
        (
            "kind = \"first_order\"\ntime_constant = nan\n",
            &["codegen.prefilter.time_constant", "finite"],
        ),
        (
            "kind = \"first_order\"\n",
            &["codegen.prefilter.time_constant", "missing"],
        ),
        (
            "kind = \"none\"\ntime_constant = 0.02\n",
            &["codegen.prefilter.time_constant", "first_order"],
        ),
        (
            "kind = \"second_order\"\n",
            &["codegen.prefilter.kind", "first_order"],
        ),
        (
            "kind = \"first_order\"\ntau = 0.02\n",
            &["codegen.prefilter", "tau"],
        ),
    ] {
        let (_dir, path) = config_with(section);
        let output = muplc().arg("config").arg(&path).output().expect("runs");
        assert_eq!(output.status.code(), Some(2), "{section}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        for needle in needles {
            assert!(
                stderr.contains(needle),
                "{section}: `{needle}` not in {stderr}"
            );
        }
    }
}

#[test]
fn the_section_is_in_the_canonical_config_only_when_on() {
    let (_dir, path) = config_with("kind = \"first_order\"\ntime_constant = 0.02\n");
    let output = muplc().arg("config").arg(&path).output().expect("runs");
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).expect("utf-8");
    let config = muplc::config::Config::from_toml_str(&text, "stdout").expect("parses back");
    assert_eq!(
        config.codegen.prefilter,
        muplc::codegen::PrefilterOptions::first_order(0.02)
    );
    let default = muplc::config::Config::default().canonical_toml();
    assert!(!default.contains("prefilter"), "{default}");
    let (_dir, path) = config_with("kind = \"none\"\n");
    let output = muplc().arg("config").arg(&path).output().expect("runs");
    let text = String::from_utf8(output.stdout).expect("utf-8");
    let off = muplc::config::Config::from_toml_str(&text, "stdout").expect("parses back");
    assert_eq!(
        off.hash(),
        muplc::config::Config {
            name: "pf".into(),
            ..Default::default()
        }
        .hash()
    );
}
