//! Memory: the size check made before anything large is allocated ([`ensure_fits`]),
//! zeroed outputs advised as huge pages ([`zeroed_vec`]) and the copy that fills them
//! ([`parallel_copy`]). It uses only the error type, so that the samples and the sampling
//! within a tolerance, which both allocate, depend on it and not on each other.

use crate::error::{Error, Result};

/// `n` zeros, in memory the kernel is asked to back with transparent huge pages before
/// any of it is touched: where they are given only on request (Linux's `madvise` mode, a
/// common default), writing a large output then takes a page fault per 2 MiB rather than
/// per 4 KiB (about 15 % of placing by tolerance at 1e-4 on the benchmark batch).
pub fn zeroed_vec<T: Clone + Default>(n: usize) -> Vec<T> {
    let v = vec![T::default(); n];
    advise_huge_pages(&v);
    v
}

#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn advise_huge_pages<T>(v: &[T]) {
    const HUGE: usize = 2 << 20;
    let start = v.as_ptr() as usize;
    let (first, end) = (
        start.next_multiple_of(HUGE),
        (start + size_of_val(v)) / HUGE * HUGE,
    );
    if first < end {
        // SAFETY: advice on whole pages inside `v`'s allocation, which is live; it changes
        // no contents, and where it fails (ignored) the pages stay as they were.
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages<T>(_: &[T]) {}

/// Copies `src` into `dst` on every core, one piece per thread, so that each `memcpy` is
/// large enough for the C library to use streaming (non-temporal) stores, which skip
/// reading the destination first.
pub fn parallel_copy(dst: &mut [f32], src: &[f32]) {
    use rayon::prelude::*;
    let piece = dst
        .len()
        .div_ceil(rayon::current_num_threads())
        .max(1 << 16);
    dst.par_chunks_mut(piece)
        .zip(src.par_chunks(piece))
        .for_each(|(d, s)| d.copy_from_slice(s));
}

/// Refuses an allocation of `bytes` larger than the memory this machine has free.
pub fn ensure_fits(what: &str, bytes: u128) -> Result<()> {
    let limit = available_memory().unwrap_or(isize::MAX as u64);
    if bytes > u128::from(limit) {
        return Err(Error::TooLarge {
            what: format!("{what} (only {limit} bytes of memory are available)"),
            bytes,
        });
    }
    Ok(())
}

/// `MemAvailable` from `/proc/meminfo`, in bytes, where the system reports it.
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}
