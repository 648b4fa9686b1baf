//! When a [`VecEnv`](crate::VecEnv) starts the next episode of an env whose episode ended:
//! gymnasium's three autoreset modes.

use serde::{Deserialize, Serialize};

/// How a vector env resets an env whose episode ended (gymnasium's `AutoresetMode`). The
/// physics is the same in every mode: an ended env's next episode is the one `reset(None)`
/// draws, whenever it is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AutoresetMode {
    /// Reset within the step that ends the episode: the row of `obs` is already the next
    /// episode's first observation, the ended episode's last one is in `final_obs` (what
    /// stable-baselines3 expects).
    #[default]
    SameStep,
    /// Reset in the step after the one that ends the episode: the ending step returns the last
    /// observation; the next step ignores that env's action and returns the reset observation
    /// with reward 0 and both flags false (gymnasium's default).
    NextStep,
    /// Never reset by itself: stepping an env whose episode ended is an error until
    /// [`VecEnv::reset_some`](crate::VecEnv::reset_some) resets it.
    Disabled,
}

crate::named_enum!(AutoresetMode: "autoreset mode" {
    SameStep => "same_step",
    NextStep => "next_step",
    Disabled => "disabled",
});
