//! What the QEMU comparison tests share.

/// The QEMU log named by the environment variable `var` (`firmware/check.sh` sets it after running the binary), or
/// `None` with a note on stderr when it is not set: the comparison then has nothing to compare and is skipped.
pub fn qemu_log(var: &str) -> Option<String> {
    let Some(path) = std::env::var_os(var) else {
        eprintln!("{var} not set: run firmware/check.sh to compare a QEMU run");
        return None;
    };
    Some(std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{var}={}: {e}", path.to_string_lossy())))
}
