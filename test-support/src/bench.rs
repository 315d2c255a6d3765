//! What the benchmarks share: CPU time of the calling thread, and variants
//! measured side by side, interleaved, best of several rounds (the machine
//! is shared: the least time is the one least disturbed).

use std::time::Duration;

/// CPU time the calling thread has used (CLOCK_THREAD_CPUTIME_ID): time
/// the scheduler gives to others does not count.
pub fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid timespec to write; the clock id is POSIX's.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// The CPU time of one call of `f`, in s.
pub fn cpu_seconds(f: &mut dyn FnMut()) -> f64 {
    let start = thread_cpu_time();
    f();
    (thread_cpu_time() - start).as_secs_f64()
}

/// The least CPU time (s) of each variant over `rounds` rounds, the
/// variants run one after the other within each round.
pub fn best_of_interleaved(rounds: usize, variants: &mut [&mut dyn FnMut()]) -> Vec<f64> {
    let mut best = vec![f64::INFINITY; variants.len()];
    for _ in 0..rounds {
        for (b, f) in best.iter_mut().zip(variants.iter_mut()) {
            *b = b.min(cpu_seconds(*f));
        }
    }
    best
}

/// The least CPU time per item (ns) of `run` on each of `variants`, a run
/// doing `items` items, the variants interleaved over `rounds` rounds (see
/// [`best_of_interleaved`]).
pub fn best_ns_per_item<V: Copy>(
    rounds: usize,
    variants: &[V],
    items: usize,
    run: impl Fn(V),
) -> Vec<f64> {
    let run = &run;
    let mut boxed: Vec<Box<dyn FnMut() + '_>> = variants
        .iter()
        .map(|&v| Box::new(move || run(v)) as Box<dyn FnMut() + '_>)
        .collect();
    let mut refs: Vec<&mut dyn FnMut()> = boxed.iter_mut().map(|v| &mut **v as _).collect();
    best_of_interleaved(rounds, &mut refs)
        .into_iter()
        .map(|s| s * 1e9 / items as f64)
        .collect()
}

/// Pins the calling thread to one CPU of those it may run on (the last):
/// figures steadier than when the scheduler moves it. Builds run before,
/// so that they keep every CPU.
pub fn pin_to_one_cpu() -> Option<usize> {
    // SAFETY: cpu_set_t is plain data, zeroed is the empty set; the calls
    // get and set the calling thread's (pid 0) mask of that size.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        let size = size_of::<libc::cpu_set_t>();
        if libc::sched_getaffinity(0, size, &mut set) != 0 {
            return None;
        }
        let cpu = (0..libc::CPU_SETSIZE as usize)
            .rev()
            .find(|&c| libc::CPU_ISSET(c, &set))?;
        libc::CPU_ZERO(&mut set);
        libc::CPU_SET(cpu, &mut set);
        (libc::sched_setaffinity(0, size, &set) == 0).then_some(cpu)
    }
}
