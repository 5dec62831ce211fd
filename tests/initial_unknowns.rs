//! The InitialUnknowns of modelDescription.xml against the FMU model: in
//! Initialization Mode every known is changed in turn, and exactly the
//! declared initial unknowns may move (`cargo xtask model-structure` derives
//! the lists from the physics; this checks them through the binding).

use quartercar::fmi::{Causality, Model, Phase};
use quartercar::md::{self, BooleanVar, IntegerVar, RealVar};
use quartercar::quartercar::QuarterCar;

fn value_of(car: &mut QuarterCar, name: &str) -> u64 {
    match (RealVar::named(name), BooleanVar::named(name)) {
        (Some(var), _) => car.get_real(var.vr()).unwrap().to_bits(),
        (_, Some(var)) => u64::from(car.get_boolean(var.vr()).unwrap()),
        _ => panic!("{name} is no Real or Boolean variable"),
    }
}

/// A car in Initialization Mode with `known` changed from the base (None: refused).
fn changed(base: &QuarterCar, known: &str) -> Option<QuarterCar> {
    let mut car = base.clone();
    let phase = Phase::Initialization;
    if let Some(var) = RealVar::named(known) {
        let v = car.get_real(var.vr()).unwrap();
        let new = if v == 0.0 { 0.013 } else { v * 1.1 };
        car.check_real(var.vr(), new, phase).ok()?;
        car.set_real(var.vr(), new);
    } else if let Some(var) = IntegerVar::named(known) {
        let v = car.get_integer(var.vr()).unwrap();
        let new = if v < var.range().1 { v + 1 } else { v - 1 };
        car.check_integer(var.vr(), new, phase).ok()?;
        car.set_integer(var.vr(), new);
    } else {
        let var = BooleanVar::named(known).unwrap();
        let v = car.get_boolean(var.vr()).unwrap();
        car.check_boolean(var.vr(), !v, phase).ok()?;
        car.set_boolean(var.vr(), !v);
    }
    Some(car)
}

#[test]
fn initial_unknowns_depend_on_exactly_the_declared_knowns() {
    // In Initialization Mode, change one known at a time (every input
    // and parameter) from generic points inside the road feature, one
    // per road type, and note
    // which initial unknowns change: each change must be declared, and
    // each declared dependency must show in some point.
    let knowns: Vec<&str> = RealVar::ALL
        .iter()
        .filter(|var| matches!(var.causality(), Causality::Input | Causality::Parameter))
        .map(|var| var.name())
        .chain(IntegerVar::ALL.iter().map(|var| var.name()))
        .chain(BooleanVar::ALL.iter().filter(|var| var.causality() == Causality::Parameter).map(|var| var.name()))
        .collect();
    let mut observed: std::collections::BTreeSet<(&str, &str)> = Default::default();
    for (road_type, external) in (0..=7).flat_map(|r| [(r, false), (r, true)]) {
        let mut base = QuarterCar::new();
        base.set_boolean(BooleanVar::bodyExternal.vr(), external);
        base.set_real(RealVar::y_B.vr(), 0.007);
        base.set_real(RealVar::v_B.vr(), -0.05);
        base.set_real(RealVar::d_R.vr(), 30.0);
        base.set_real(RealVar::y_S.vr(), 0.004);
        base.set_real(RealVar::F_A.vr(), 120.0);
        base.set_real(RealVar::roadStart.vr(), -0.013);
        base.set_real(RealVar::roadLength.vr(), 0.5);
        base.set_input_derivative(RealVar::y_S.vr(), 1, 0.3);
        base.set_integer(IntegerVar::roadType.vr(), road_type);
        for known in &knowns {
            let Some(mut car) = changed(&base, known) else { continue };
            let mut before = base.clone();
            for (unknown, _) in md::INITIAL_DEPENDENCIES {
                if value_of(&mut car, unknown) != value_of(&mut before, unknown) {
                    observed.insert((unknown, known));
                }
            }
        }
    }
    let declared: std::collections::BTreeSet<(&str, &str)> =
        md::INITIAL_DEPENDENCIES.iter().flat_map(|(u, deps)| deps.iter().map(move |d| (*u, *d))).collect();
    let undeclared: Vec<_> = observed.difference(&declared).collect();
    assert!(undeclared.is_empty(), "initial unknowns changing with undeclared knowns: {undeclared:?}");
    let unseen: Vec<_> = declared.difference(&observed).collect();
    assert!(unseen.is_empty(), "declared initial dependencies with no effect: {unseen:?}");
}
