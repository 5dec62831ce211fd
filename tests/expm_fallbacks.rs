//! The count of discretizations that fell back to the augmented expm
//! (`solver::expm_fallbacks`), exactly. The count is process-wide, so this
//! binary holds this one test and nothing else adds to it.

use quartercar::physics::model::{Mode, StateSpace};
use quartercar::physics::params::Parameters;
use quartercar::physics::solver::{Discretization, Solver, expm_fallbacks};
use quartercar::physics::spectral::CLOSE_REAL_PAIRS;

#[test]
fn every_fallback_is_counted_once_and_nothing_else() {
    assert_eq!(expm_fallbacks(), 0, "nothing discretized yet");
    // Real eigenvalues of the two pairs within 1 %: the splitting is refused.
    let ss = StateSpace::new(&CLOSE_REAL_PAIRS);
    let mut solver = Solver::for_model(ss);
    assert!(!solver.uses_spectral());
    let (d, fresh) = solver.discretization_for(1e-3).unwrap();
    assert!(fresh);
    assert_eq!(*d, Discretization::new(&ss, 1e-3).unwrap(), "the fallback is the augmented expm");
    assert_eq!(expm_fallbacks(), 1, "a new step size: one fallback");
    // Cached: no new discretization.
    assert!(!solver.discretization_for(1e-3).unwrap().1);
    assert_eq!(expm_fallbacks(), 1, "a cached step size costs none");
    // The uncached discretization (contact-switch location) counts too.
    assert!(solver.exact(2e-3).is_ok());
    assert_eq!(expm_fallbacks(), 2);
    // Discretization::new itself is the reference, not a fallback.
    assert!(Discretization::new(&ss, 3e-3).is_ok());
    assert_eq!(expm_fallbacks(), 2);
    // A refused step size computes nothing and counts nothing.
    assert!(solver.discretization_for(f64::INFINITY).is_err());
    assert_eq!(expm_fallbacks(), 2);
    // The default car takes the splitting in every mode: no fallback.
    let p = Parameters { tire_lift_off: true, travel_limit: 0.03, c_stop: 2e5, ..Parameters::default() };
    for mode in 0..Mode::COUNT {
        let mut s = Solver::for_model(StateSpace::for_mode(&p, Mode::from_index(mode)));
        assert!(s.uses_spectral(), "mode {mode}");
        assert!(s.discretization_for(1e-3).is_ok() && s.exact(2e-3).is_ok());
    }
    assert_eq!(expm_fallbacks(), 2, "the splitting counts no fallback");
}
