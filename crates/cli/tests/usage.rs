//! Usage errors (clap's) follow the CLI's contract: exit 2 and one line naming the flag.

mod common;

#[test]
fn usage_errors_are_one_line_naming_the_flag() {
    let dir = common::temp_dir("usage");
    common::refused_cleanly(
        &dir,
        &["study", "next", "x.db", "--rate", "abc"],
        2,
        &["--rate", "abc"],
    );
    common::refused_cleanly(&dir, &["fly"], 2, &["--trajectory", "ROBOT"]);
    common::refused_cleanly(&dir, &["analyze", "f.toml", "--bogus"], 2, &["--bogus"]);
    common::refused_cleanly(&dir, &["no-such-command"], 2, &["no-such-command"]);
}

#[test]
fn help_and_version_still_print_and_succeed() {
    let out = common::shareguard().arg("--version").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("shareguard "));
    let out = common::shareguard()
        .args(["fly", "--help"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("Usage: shareguard fly"));
}
