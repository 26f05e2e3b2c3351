//! Records the git commit the engine is built from as `EVTRACTION_GIT_COMMIT` (`unknown` without
//! git or outside a checkout); never fails the build.

use std::path::Path;
use std::process::Command;

/// `git <args>` in this crate's directory, its trimmed stdout if it succeeded.
fn git(args: &[&str]) -> Option<String> {
    let dir = std::env::var("CARGO_MANIFEST_DIR").ok()?;
    let out = Command::new("git").args(args).current_dir(dir).output().ok()?;
    let text = String::from_utf8(out.stdout).ok()?;
    (out.status.success() && !text.trim().is_empty()).then(|| text.trim().to_string())
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let commit =
        git(&["rev-parse", "HEAD"]).filter(|c| c.len() == 40 && c.bytes().all(|b| b.is_ascii_hexdigit()));
    if commit.is_some() {
        // Re-run when HEAD moves: HEAD itself (a detached checkout), the branch it names, and
        // packed-refs (where the branch lives once packed).
        let mut watched = vec!["HEAD".to_string(), "packed-refs".to_string()];
        if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
            watched.push(branch);
        }
        for name in watched {
            if let Some(p) = git(&["rev-parse", "--path-format=absolute", "--git-path", &name])
                && Path::new(&p).exists()
            {
                println!("cargo:rerun-if-changed={p}");
            }
        }
    }
    println!("cargo:rustc-env=EVTRACTION_GIT_COMMIT={}", commit.as_deref().unwrap_or("unknown"));
}
