//! The binary's TUI entry points: `apex` without a terminal prints the
//! default lap's summary (never waits for a screen); `apex tui --headless`
//! prints a frame.

use std::process::{Command, Stdio};

fn apex() -> Command {
    Command::new(env!("CARGO_BIN_EXE_apex"))
}

#[test]
fn no_subcommand_without_a_terminal_prints_the_summary() {
    let out = apex()
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("lap time"), "{text}");
    assert!(
        !text.contains('\u{1b}'),
        "no terminal escape codes in a pipe"
    );
}

#[test]
fn headless_frame_at_80x24() {
    let out = apex()
        .args(["tui", "--headless", "--frames", "3", "--size", "80x24"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 24, "{text}");
    assert!(text.contains("g-g") && text.contains("setup"), "{text}");
}

#[test]
fn bad_size_is_an_input_error() {
    let out = apex()
        .args(["tui", "--headless", "--size", "big"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("--size") && err.contains("WIDTHxHEIGHT"),
        "{err}"
    );
}

#[test]
fn bad_car_key_is_an_input_error() {
    let out = apex()
        .args([
            "tui",
            "--headless",
            "--set",
            "setup.spring_front_n_per_mm=-1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("setup.spring_front_n_per_mm"), "{err}");
}

#[test]
fn tui_without_a_terminal_refuses_instead_of_hanging() {
    let out = apex()
        .arg("tui")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("not a terminal") && err.contains("--headless"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}
