//! Sizes checked before anything is allocated: products that would overflow, and
//! allocations larger than the machine's available memory (an allocation failure
//! aborts the host process; a refusal does not).
use crate::error::{invalid, Error, Result};
use std::path::Path;

/// The bytes of `path`, refused (by `key`) above `limit` bytes before it is read in
/// full: a scene, height map or run file that is not what it should be (`/dev/zero`, a
/// runaway file) cannot exhaust the memory.
pub fn read_bounded(path: &Path, limit: u64, key: &str, what: &str) -> Result<Vec<u8>> {
    use std::io::Read as _;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = vec![];
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes).map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > limit {
        return invalid!(
            key,
            "{}: {what} is at most {limit} bytes, this one is larger",
            path.display()
        );
    }
    Ok(bytes)
}

/// The bound on a run file read back (`checkpoint.bin`, `history.csv`): a quarter of
/// the memory available.
pub fn run_file_limit() -> u64 {
    available_memory() / 4
}

/// `a * b` or an error naming `what` when it overflows.
pub fn product(what: &str, a: usize, b: usize) -> Result<usize> {
    match a.checked_mul(b) {
        Some(x) => Ok(x),
        None => invalid!(&what, "{a} x {b} overflows"),
    }
}

/// Memory a new allocation can take (bytes): the least of what the machine has
/// (Linux's `MemAvailable` plus free swap), what the process's address-space limit
/// leaves (`ulimit -v`) and what its cgroup's memory limit leaves (a container's or a
/// batch job's); unlimited where none can be read.
pub fn available_memory() -> u64 {
    meminfo_with_swap("MemAvailable:", "SwapFree:").min(address_space_left()).min(cgroup_left())
}

/// What RLIMIT_AS (`ulimit -v`) leaves over the process's mapped memory (`VmSize`).
fn address_space_left() -> u64 {
    let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes the struct it is given.
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } != 0
        || limit.rlim_cur == libc::RLIM_INFINITY
    {
        return u64::MAX;
    }
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    limit.rlim_cur.saturating_sub(meminfo_bytes(&status, "VmSize:").unwrap_or(0))
}

/// What the process's cgroup memory limit leaves over its use: v2 (`memory.max`,
/// `memory.current`) or v1 (`memory.limit_in_bytes`, `memory.usage_in_bytes`).
fn cgroup_left() -> u64 {
    let Ok(groups) = std::fs::read_to_string("/proc/self/cgroup") else { return u64::MAX };
    let read =
        |path: String| -> Option<u64> { std::fs::read_to_string(path).ok()?.trim().parse().ok() };
    let left = |limit: Option<u64>, used: Option<u64>| match (limit, used) {
        (Some(l), Some(u)) => l.saturating_sub(u),
        _ => u64::MAX,
    };
    groups
        .lines()
        .filter_map(|l| {
            let (ids, path) = l.split_once(':').and_then(|(_, r)| r.split_once(':'))?;
            Some(match ids {
                "" => {
                    let d = format!("/sys/fs/cgroup{path}");
                    left(read(format!("{d}/memory.max")), read(format!("{d}/memory.current")))
                }
                "memory" => {
                    let d = format!("/sys/fs/cgroup/memory{path}");
                    left(
                        read(format!("{d}/memory.limit_in_bytes")),
                        read(format!("{d}/memory.usage_in_bytes")),
                    )
                }
                _ => u64::MAX,
            })
        })
        .fold(u64::MAX, u64::min)
}

/// The machine's memory and swap in bytes (`MemTotal` + `SwapTotal`; u64::MAX when
/// unknown): no array a caller hands over can be larger.
/// Read once per process: the C ABI checks every array it is handed against it, also
/// in each `fretting_step`.
pub fn total_memory() -> u64 {
    static TOTAL: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *TOTAL.get_or_init(|| meminfo_with_swap("MemTotal:", "SwapTotal:"))
}

/// `/proc/meminfo`'s field `memory` plus its field `swap` (0 if absent), in bytes;
/// unlimited where the file or `memory` cannot be read.
fn meminfo_with_swap(memory: &str, swap: &str) -> u64 {
    let Ok(text) = std::fs::read_to_string("/proc/meminfo") else { return u64::MAX };
    match meminfo_bytes(&text, memory) {
        Some(m) => m.saturating_add(meminfo_bytes(&text, swap).unwrap_or(0)),
        None => u64::MAX,
    }
}

/// A `/proc/meminfo` field in bytes.
fn meminfo_bytes(text: &str, name: &str) -> Option<u64> {
    text.lines()
        .find(|l| l.starts_with(name))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<u64>().ok())
        .map(|kb| kb.saturating_mul(1024))
}

/// `len` zeros, written rather than mapped. A buffer accumulated into (read before it is
/// written) then faults each page in once; calloc's fresh pages are first mapped to the
/// kernel's shared zero page and copied at the first write, a second fault with a TLB
/// flush on every core. From 2 MB on the kernel may back it by transparent huge pages
/// (page faults serialise on the address space's lock; what both cost on the paper's
/// punch: `docs/solver-measurements.md`).
pub(crate) fn zeros(len: usize) -> Vec<f64> {
    let mut v: Vec<f64> = Vec::with_capacity(len);
    #[cfg(target_os = "linux")]
    {
        const PAGE: usize = 4096;
        let start = v.as_mut_ptr() as usize;
        let (first, last) =
            (start.div_ceil(PAGE) * PAGE, (start + len * std::mem::size_of::<f64>()) / PAGE * PAGE);
        // Only an allocation of its own (glibc maps those above 32 MB at most) is advised.
        if last >= first + (2 << 20) {
            // SAFETY: the range lies inside `v`'s allocation; the advice changes how its
            // pages are backed, not their contents.
            unsafe { libc::madvise(first as *mut libc::c_void, last - first, libc::MADV_HUGEPAGE) };
        }
    }
    v.resize(len, 0.0);
    v
}

/// Refuses an allocation of `bytes` for `what` that cannot fit in memory; `key` names
/// the input that sets its size.
pub fn require(key: &str, what: &str, bytes: u64) -> Result<()> {
    let free = available_memory();
    if bytes > free {
        return invalid!(
            key,
            "{what} would take {} of memory, this process has {} available (the machine's free memory and swap, its ulimit -v or its cgroup's limit)",
            human(bytes),
            human(free)
        );
    }
    Ok(())
}

/// `1.5 GB`, `320 MB`, `12 kB`.
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    match b {
        b if b >= 1e12 => format!("{:.1} TB", b / 1e12),
        b if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        b if b >= 1e6 => format!("{:.0} MB", b / 1e6),
        b => format!("{:.0} kB", b / 1e3),
    }
}

/// Bytes of a dense `n x n` matrix of f64, or an error when the count overflows.
pub fn dense_bytes(what: &str, n: usize) -> Result<u64> {
    Ok(product(what, product(what, n, n)?, 8)? as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overflow_and_absurd_allocations_are_refused() {
        assert!(product("x", usize::MAX, 2).unwrap_err().to_string().contains("overflows"));
        assert_eq!(product("x", 3, 4).unwrap(), 12);
        assert!(dense_bytes("W", 1 << 40).is_err());
        assert!(require("n", "W", u64::MAX - 1).is_err() || available_memory() == u64::MAX);
        assert!(require("n", "a few bytes", 16).is_ok());
        assert_eq!(human(1_500_000_000), "1.5 GB");
    }
}
