//! What fresh memory costs on this machine: the first write to memory the process has not
//! touched before (a page fault, the kernel zeroing the page, and in a virtual machine
//! perhaps the host backing it), against rewriting memory already touched. The solver's
//! setup touches its peak memory once (the paper's punch: 160 MB, 44 k pages of 4 kB), so
//! this rate is part of its floor. Five ways, each on a fresh anonymous map of MB
//! megabytes: 4 kB pages written one by one; the map populated by the kernel in one call
//! (`MAP_POPULATE` when mapped, `MADV_POPULATE_WRITE` after); transparent huge pages
//! (`MADV_HUGEPAGE`, as `sizes::zeros` asks for buffers of 2 MB and more) written one by
//! one; and, for scale, the same map written a second time. Each after an idle pause of
//! each of PAUSES seconds: a virtual machine that reports free memory to its host
//! (virtio-balloon's free page reporting, in blocks of 2 MB) hands it back a few seconds
//! after it is freed, and the next use of it faults on the host too. Prints the system's
//! huge-page settings, then one JSON object per way and pause (best and median of 3).
//!
//!     cargo run --release --example bench_fresh_memory [-- MB [PAUSES...]]   (default 100 0 3)

#[cfg(target_os = "linux")]
fn main() {
    use std::time::{Duration, Instant};
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mb: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(100);
    let pauses: Vec<f64> = match args.get(1..).filter(|p| !p.is_empty()) {
        Some(p) => p.iter().filter_map(|a| a.parse().ok()).collect(),
        None => vec![0.0, 3.0],
    };
    let read = |path: &str| {
        std::fs::read_to_string(path)
            .map(|s| s.trim().to_string())
            .unwrap_or_else(|_| "unreadable".into())
    };
    println!(
        "{{\"thp_enabled\": \"{}\", \"thp_defrag\": \"{}\", \"virtio_balloon\": {}, \"page_reporting_order\": \"{}\"}}",
        read("/sys/kernel/mm/transparent_hugepage/enabled"),
        read("/sys/kernel/mm/transparent_hugepage/defrag"),
        std::path::Path::new("/sys/bus/virtio/drivers/virtio_balloon").exists(),
        read("/sys/module/page_reporting/parameters/page_reporting_order")
    );
    const PAGE: usize = 4096;
    let bytes = mb << 20;
    // Seconds to write one byte of each 4 kB page of a new map made with `flags` (and
    // `advice`, when given): the first touch, or with `twice` the second.
    let touch = |flags: i32, advice: Option<i32>, twice: bool| -> f64 {
        let t0 = Instant::now();
        // SAFETY: a private anonymous map of `bytes`, written only inside its bounds and
        // unmapped before returning.
        unsafe {
            let p = libc::mmap(
                std::ptr::null_mut(),
                bytes,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS | flags,
                -1,
                0,
            );
            assert!(p != libc::MAP_FAILED, "mmap of {mb} MB failed");
            if let Some(a) = advice {
                libc::madvise(p, bytes, a);
            }
            let base = p as *mut u8;
            let write = |value: u8| {
                (0..bytes)
                    .step_by(PAGE)
                    .for_each(|off| std::ptr::write_volatile(base.add(off), value))
            };
            let start = if twice {
                write(1);
                Instant::now()
            } else {
                t0
            };
            write(2);
            let s = start.elapsed().as_secs_f64();
            libc::munmap(p, bytes);
            s
        }
    };
    let ways: [(&str, i32, Option<i32>, bool); 5] = [
        ("4 kB pages, first write", 0, None, false),
        ("populated by the kernel (MAP_POPULATE)", libc::MAP_POPULATE, None, false),
        (
            "populated by the kernel (MADV_POPULATE_WRITE)",
            0,
            Some(libc::MADV_POPULATE_WRITE),
            false,
        ),
        ("huge pages (MADV_HUGEPAGE), first write", 0, Some(libc::MADV_HUGEPAGE), false),
        ("4 kB pages, second write", 0, None, true),
    ];
    let pages = (bytes / PAGE) as f64;
    for &pause in &pauses {
        for (name, flags, advice, twice) in ways {
            let mut t: Vec<f64> = (0..3)
                .map(|_| {
                    std::thread::sleep(Duration::from_secs_f64(pause));
                    touch(flags, advice, twice)
                })
                .collect();
            t.sort_by(f64::total_cmp);
            println!(
                "{{\"way\": \"{name}\", \"pause_s\": {pause}, \"megabytes\": {mb}, \"us_per_4kB_best\": {:.2}, \"us_per_4kB_median\": {:.2}, \"ms_median\": {:.1}}}",
                t[0] / pages * 1e6,
                t[1] / pages * 1e6,
                t[1] * 1e3
            );
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn main() {
    println!("bench_fresh_memory measures Linux's page faults; this is not Linux");
}
