//! Cancellation of long calls: a [`Cancel`] token the runner, the tuner and the vector env poll
//! between flights, evaluations, environments and every [`Cancel::POLL_STEPS`] physics steps.
//!
//! A front end opens a [`CancelScope`], hands its [`token`](CancelScope::token) to the work and
//! calls [`CancelScope::cancel`] from another thread (the Python binding does so on Ctrl-C). The
//! work then returns its crate's `Interrupted` error within one poll interval. The token is
//! `Copy` (it lives in `Copy` option structs such as `FlightOptions`), so it points at a flag
//! in a static pool of [`SLOTS`] flags that the scope owns while it lives; when every slot is
//! taken a scope leaks a flag of its own rather than fail.

use std::sync::atomic::{AtomicBool, Ordering};

/// Flags in the static pool (concurrent scopes before a scope leaks one flag).
pub const SLOTS: usize = 256;

static FLAGS: [AtomicBool; SLOTS] = [const { AtomicBool::new(false) }; SLOTS];
static USED: [AtomicBool; SLOTS] = [const { AtomicBool::new(false) }; SLOTS];

/// A cancellation token: never cancelled by default. Not part of what a flight is, so two
/// tokens always compare equal and serialisation skips it.
///
/// ```
/// use quadsmc_env::cancel::{Cancel, CancelScope};
/// assert!(!Cancel::never().is_cancelled());
/// let scope = CancelScope::new();
/// let token = scope.token();
/// assert!(!token.is_cancelled());
/// scope.cancel();
/// assert!(token.is_cancelled());
/// ```
#[derive(Clone, Copy, Default)]
pub struct Cancel {
    flag: Option<&'static AtomicBool>,
}

impl Cancel {
    /// Physics steps between two polls inside one flight (a power of two).
    pub const POLL_STEPS: u64 = 1024;

    /// A token that is never cancelled.
    pub const fn never() -> Self {
        Self { flag: None }
    }

    /// Whether the work should stop now.
    #[inline]
    pub fn is_cancelled(&self) -> bool {
        self.flag.is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

impl std::fmt::Debug for Cancel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Cancel({})", self.is_cancelled())
    }
}

impl PartialEq for Cancel {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Owns one cancellation flag while it lives; its tokens must not outlive it (a later scope may
/// reuse the flag).
#[derive(Debug)]
pub struct CancelScope {
    slot: Option<usize>,
    flag: &'static AtomicBool,
}

impl CancelScope {
    /// A scope with a cleared flag.
    pub fn new() -> Self {
        for (i, used) in USED.iter().enumerate() {
            if used
                .compare_exchange(false, true, Ordering::AcqRel, Ordering::Relaxed)
                .is_ok()
            {
                FLAGS[i].store(false, Ordering::Release);
                return Self {
                    slot: Some(i),
                    flag: &FLAGS[i],
                };
            }
        }
        Self {
            slot: None,
            flag: Box::leak(Box::new(AtomicBool::new(false))),
        }
    }

    /// The token the work polls.
    pub fn token(&self) -> Cancel {
        Cancel {
            flag: Some(self.flag),
        }
    }

    /// Asks the work to stop.
    pub fn cancel(&self) {
        self.flag.store(true, Ordering::Release);
    }
}

impl Default for CancelScope {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for CancelScope {
    fn drop(&mut self) {
        if let Some(i) = self.slot {
            FLAGS[i].store(false, Ordering::Release);
            USED[i].store(false, Ordering::Release);
        }
    }
}
