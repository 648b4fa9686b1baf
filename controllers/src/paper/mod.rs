//! The paper, checked: its comparison flown again, its simplified plant, and the study that
//! says the simulator's numbers belong to the controllers and not to the integration step.
//!
//! [`reproduce`] flies Table 3's comparison (the four SMCs with Table 2's gains and the two
//! baselines through every paper scenario) into `results.json`; [`paper_model`] is the paper's
//! own simplified Euler-angle model as a third plant, the independent check of the controllers;
//! [`convergence`] flies the same hover at several physics rates on both backends.

pub mod convergence;
pub mod paper_model;
pub mod reproduce;
