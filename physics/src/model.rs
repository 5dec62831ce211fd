//! The linear state-space model  ẋ = A x + B u + E u̇,  y = C x + D u + F u̇.
//!
//! State x = [y_A, v_A, y_R, v_R] (displacements from static equilibrium,
//! positive up), input u = [y_S, F_A, y_B, v_B], output y as listed in [`out`].
//!
//! m_A·ÿ_A = −c_A (y_A − y_R) − d_A (v_A − v_R) + F_A
//! m_R·ÿ_R =  c_A (y_A − y_R) + d_A (v_A − v_R) − F_A − c_R (y_R − y_S) − d_R (v_R − ẏ_S)
//!
//! The u̇ terms (E, F) carry the tyre damper's d_R·ẏ_S: zero when inputs are
//! held constant over a step, the input slope under first-order hold. With `body_fixed` the body rows vanish and
//! the wheel obeys the seed's m·ÿ = −d·ẏ − c_A·y − c_R·(y − y_S).
//!
//! With `body_external` the body is outside the model: its rows are ẏ_A = ẏ_B,
//! v̇_A = v̇_B (E only), so a body state that starts equal to its input
//! follows that input's first-order hold exactly and the wheel sees it
//! through the coupling of A. B has no y_B, v_B columns in any
//! configuration: a step with held inputs needs only the first two columns of Γ.

use super::params::Parameters;
use nalgebra::{SMatrix, SVector};

/// Number of states.
pub const NX: usize = st::NAMES.len();
/// Number of inputs.
pub const NU: usize = inp::NAMES.len();
/// Number of outputs.
pub const NY: usize = out::NAMES.len();

/// State vector [y_A, v_A, y_R, v_R].
pub type State = SVector<f64, NX>;
/// Input vector [y_S, F_A, y_B, v_B].
pub type Input = SVector<f64, NU>;
/// Output vector, indexed by [`out`].
pub type Output = SVector<f64, NY>;

/// A module of vector indices 0, 1, … in the order listed, with the public
/// name of each (the FMU's variable names) in `NAMES`.
macro_rules! indices {
    ($(#[doc = $mdoc:literal])* $module:ident { $( $(#[doc = $doc:literal])* $id:ident = $name:literal, )* }) => {
        $(#[doc = $mdoc])*
        pub mod $module {
            #[allow(non_camel_case_types, clippy::upper_case_acronyms)]
            enum Index {
                $( $id, )*
            }
            $( $(#[doc = $doc])* pub const $id: usize = Index::$id as usize; )*
            /// The public name of each index.
            pub const NAMES: [&str; [$(Index::$id),*].len()] = [$($name),*];
        }
    };
}

indices! {
    /// Indices into [`State`].
    st {
        /// Body displacement.
        Y_A = "y_A",
        /// Body velocity.
        V_A = "v_A",
        /// Wheel displacement.
        Y_R = "y_R",
        /// Wheel velocity.
        V_R = "v_R",
    }
}

indices! {
    /// Indices into [`Input`].
    inp {
        /// Road displacement.
        Y_S = "y_S",
        /// Actuator force.
        F_A = "F_A",
        /// Body corner displacement (`body_external`).
        Y_B = "y_B",
        /// Body corner velocity (`body_external`).
        V_B = "v_B",
    }
}

indices! {
    /// Indices into [`Output`]: each row of C, D, F is built in [`StateSpace::for_mode`].
    out {
        /// Body displacement \[m\].
        Y_A = "y_A",
        /// Wheel displacement \[m\].
        Y_R = "y_R",
        /// Body velocity \[m/s\].
        V_A = "v_A",
        /// Wheel velocity \[m/s\].
        V_R = "v_R",
        /// Body acceleration \[m/s²\].
        A_A = "a_A",
        /// Wheel acceleration \[m/s²\].
        A_R = "a_R",
        /// y_A − y_R \[m\].
        SUSPENSION_TRAVEL = "suspensionTravel",
        /// y_R − y_S \[m\].
        TIRE_DEFLECTION = "tireDeflection",
        /// Dynamic tyre force on the wheel, positive up \[N\].
        TIRE_FORCE = "tireForce",
        /// Suspension force on the body, positive up \[N\]: spring, damper,
        /// bump stop and F_A.
        F_B = "F_B",
        /// Total vertical tyre force, static + dynamic \[N\]: the tyreForce
        /// row plus the static tyre load, 0 in the air.
        WHEEL_LOAD = "wheelLoad",
    }
}

/// The output rows that are kinematic in every mode: (output, its entries
/// of [C | D] as (column, value), the rest 0; no F, no constant term).
/// Columns 0 … 3 are the states, 4 and 5 the inputs. [`StateSpace::for_mode`]
/// builds these rows from this table, the other rows from the forces.
pub const KINEMATIC_ROWS: [(usize, &[(usize, f64)]); 6] = [
    (out::Y_A, &[(st::Y_A, 1.0)]),
    (out::Y_R, &[(st::Y_R, 1.0)]),
    (out::V_A, &[(st::V_A, 1.0)]),
    (out::V_R, &[(st::V_R, 1.0)]),
    (out::SUSPENSION_TRAVEL, &[(st::Y_A, 1.0), (st::Y_R, -1.0)]),
    (out::TIRE_DEFLECTION, &[(st::Y_R, 1.0), (NX + inp::Y_S, -1.0)]),
];

/// Which bump stop is engaged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Stop {
    /// |suspensionTravel| within the limit.
    Free,
    /// suspensionTravel > travelLimit.
    Extension,
    /// suspensionTravel < −travelLimit.
    Compression,
}

/// The piecewise-linear regime of the contact nonlinearities.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct Mode {
    /// The tyre touches the road.
    pub contact: bool,
    /// Bump-stop state.
    pub stop: Stop,
}

impl Mode {
    /// Tyre on the road, no stop engaged: the linear model.
    pub const LINEAR: Mode = Mode { contact: true, stop: Stop::Free };
    /// Number of modes.
    pub const COUNT: usize = 6;

    /// A dense index 0 … 5 (LINEAR is 0).
    pub const fn index(self) -> usize {
        (!self.contact as usize) * 3
            + match self.stop {
                Stop::Free => 0,
                Stop::Extension => 1,
                Stop::Compression => 2,
            }
    }

    /// The mode with this index.
    pub const fn from_index(i: usize) -> Self {
        let stop = match i % 3 {
            0 => Stop::Free,
            1 => Stop::Extension,
            _ => Stop::Compression,
        };
        Mode { contact: i < 3, stop }
    }
}

/// The matrices of the linear model for one parameter set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateSpace {
    /// System matrix.
    pub a: SMatrix<f64, NX, NX>,
    /// Input matrix.
    pub b: SMatrix<f64, NX, NU>,
    /// Output matrix.
    pub c: SMatrix<f64, NY, NX>,
    /// Feed-through matrix.
    pub d: SMatrix<f64, NY, NU>,
    /// Input-rate matrix of the dynamics (d_R·ẏ_S).
    pub e: SMatrix<f64, NX, NU>,
    /// Input-rate matrix of the outputs.
    pub f: SMatrix<f64, NY, NU>,
    /// Constant term of the dynamics (lift-off, bump-stop preload).
    pub gx: State,
    /// Constant term of the outputs.
    pub gy: Output,
}

impl StateSpace {
    /// Build A, B, C, D from the parameters (the linear model).
    pub fn new(p: &Parameters) -> Self {
        Self::for_mode(p, Mode::LINEAR)
    }

    /// The affine model of one contact mode. In the air the tyre force is
    /// zero, so its dynamic part is −F_static (gravity no longer balanced);
    /// an engaged bump stop adds c_stop·(travel ∓ travelLimit) between body
    /// and wheel.
    pub fn for_mode(p: &Parameters, mode: Mode) -> Self {
        let mut a = SMatrix::<f64, NX, NX>::zeros();
        let mut b = SMatrix::<f64, NX, NU>::zeros();
        use st::*;
        a[(Y_R, V_R)] = 1.0;
        // Body-fixed: body rows stay zero, so a body at rest stays at rest.
        // External: body rows zero too (the body follows its inputs through
        // E), the wheel coupled to it.
        let coupled = p.body_external || !p.body_fixed;
        if coupled {
            a[(V_R, Y_A)] = p.c_A / p.m_R;
            a[(V_R, V_A)] = p.d_A / p.m_R;
        }
        if !p.body_fixed && !p.body_external {
            a[(Y_A, V_A)] = 1.0;
            a[(V_A, Y_A)] = -p.c_A / p.m_A;
            a[(V_A, V_A)] = -p.d_A / p.m_A;
            a[(V_A, Y_R)] = p.c_A / p.m_A;
            a[(V_A, V_R)] = p.d_A / p.m_A;
            b[(V_A, inp::F_A)] = 1.0 / p.m_A;
        }
        let (c_r, d_r) = if mode.contact { (p.c_R, p.d_R) } else { (0.0, 0.0) };
        a[(V_R, Y_R)] = -(p.c_A + c_r) / p.m_R;
        a[(V_R, V_R)] = -(p.d_A + d_r) / p.m_R;
        b[(V_R, inp::Y_S)] = c_r / p.m_R;
        b[(V_R, inp::F_A)] = -1.0 / p.m_R;
        let mut e = SMatrix::<f64, NX, NU>::zeros();
        e[(V_R, inp::Y_S)] = d_r / p.m_R;
        if p.body_external {
            e[(Y_A, inp::Y_B)] = 1.0;
            e[(V_A, inp::V_B)] = 1.0;
        }
        let mut gx = State::zeros();
        let mut gy = Output::zeros();
        if !mode.contact {
            gx[V_R] = -p.static_tire_load() / p.m_R;
            gy[out::TIRE_FORCE] = -p.static_tire_load();
        }
        let preload = match mode.stop {
            Stop::Free => None,
            Stop::Extension => Some(p.travel_limit),
            Stop::Compression => Some(-p.travel_limit),
        };
        if let Some(limit) = preload {
            // Force on the body −c_stop·(y_A − y_R − limit); the opposite on the wheel.
            let k = p.c_stop;
            if !p.body_fixed && !p.body_external {
                a[(V_A, Y_A)] -= k / p.m_A;
                a[(V_A, Y_R)] += k / p.m_A;
                gx[V_A] += k * limit / p.m_A;
            }
            if coupled {
                a[(V_R, Y_A)] += k / p.m_R;
            }
            a[(V_R, Y_R)] -= k / p.m_R;
            gx[V_R] -= k * limit / p.m_R;
        }

        let mut c = SMatrix::<f64, NY, NX>::zeros();
        let mut d = SMatrix::<f64, NY, NU>::zeros();
        for (row, entries) in KINEMATIC_ROWS {
            for &(col, v) in entries {
                if col < NX { c[(row, col)] = v } else { d[(row, col - NX)] = v }
            }
        }
        c.set_row(out::A_A, &a.row(V_A));
        d.set_row(out::A_A, &b.row(V_A));
        c.set_row(out::A_R, &a.row(V_R));
        d.set_row(out::A_R, &b.row(V_R));
        c[(out::TIRE_FORCE, Y_R)] = -c_r;
        c[(out::TIRE_FORCE, V_R)] = -d_r;
        d[(out::TIRE_FORCE, inp::Y_S)] = c_r;
        let mut f = SMatrix::<f64, NY, NU>::zeros();
        f.set_row(out::A_A, &e.row(V_A));
        f.set_row(out::A_R, &e.row(V_R));
        f[(out::TIRE_FORCE, inp::Y_S)] = d_r;
        gy[out::A_A] = gx[V_A];
        gy[out::A_R] = gx[V_R];
        c.set_row(out::WHEEL_LOAD, &c.row(out::TIRE_FORCE).clone_owned());
        d.set_row(out::WHEEL_LOAD, &d.row(out::TIRE_FORCE).clone_owned());
        f.set_row(out::WHEEL_LOAD, &f.row(out::TIRE_FORCE).clone_owned());
        // In the air −F_static + F_static: exactly 0.
        gy[out::WHEEL_LOAD] = gy[out::TIRE_FORCE] + p.static_tire_load();
        // F_B: −c_A (y_A − y_R) − d_A (v_A − v_R) + F_A − c_stop (y_A − y_R ∓ travelLimit).
        let (k, limit) = match preload {
            Some(limit) => (p.c_stop, limit),
            None => (0.0, 0.0),
        };
        c[(out::F_B, Y_A)] = -(p.c_A + k);
        c[(out::F_B, Y_R)] = p.c_A + k;
        c[(out::F_B, V_A)] = -p.d_A;
        c[(out::F_B, V_R)] = p.d_A;
        d[(out::F_B, inp::F_A)] = 1.0;
        gy[out::F_B] = k * limit;
        Self { a, b, c, d, e, f, gx, gy }
    }

    /// ẋ = A x + B u + E u̇ (+ the mode's constant term).
    pub fn derivative(&self, x: &State, u: &Input, du: &Input) -> State {
        self.a * x + self.b * u + self.e * du + self.gx
    }

    /// y = C x + D u + F u̇ (+ the mode's constant term).
    ///
    /// Six rows of C, D, F are kinematic and the same in every mode (see
    /// [`KINEMATIC_ROWS`]): they are read off x and u directly (the dense
    /// product of every row costs 10 % of the step line, by callgrind). The
    /// three force rows are the dense products. Read after every step; a
    /// test checks it against the dense product in every mode.
    pub fn output(&self, x: &State, u: &Input, du: &Input) -> Output {
        self.output_for(x, u, du, *du == Input::zeros())
    }

    /// [`Self::output`] with `held` = (u̇ == 0) already known.
    ///
    /// D has entries in the first two columns only (B has no y_B, v_B
    /// columns, and the kinematic rows read the body off the state).
    pub fn output_for(&self, x: &State, u: &Input, du: &Input, held: bool) -> Output {
        let (c, d, f, g) = (&self.c, &self.d, &self.f, &self.gy);
        let row = |i: usize| {
            let cx = c[(i, 0)] * x[0] + c[(i, 1)] * x[1] + c[(i, 2)] * x[2] + c[(i, 3)] * x[3];
            cx + (d[(i, 0)] * u[0] + d[(i, 1)] * u[1])
        };
        let (mut a_a, mut a_r, mut force) = (row(out::A_A), row(out::A_R), row(out::TIRE_FORCE));
        // Held inputs: no F u̇ terms (they would be ±0 and could turn a −0 into +0).
        if !held {
            let rate = |i: usize| (f[(i, 0)] * du[0] + f[(i, 1)] * du[1]) + (f[(i, 2)] * du[2] + f[(i, 3)] * du[3]);
            (a_a, a_r, force) = (a_a + rate(out::A_A), a_r + rate(out::A_R), force + rate(out::TIRE_FORCE));
        }
        let mut y = Output::zeros();
        y[out::Y_A] = x[st::Y_A];
        y[out::Y_R] = x[st::Y_R];
        y[out::V_A] = x[st::V_A];
        y[out::V_R] = x[st::V_R];
        y[out::A_A] = a_a + g[out::A_A];
        y[out::A_R] = a_r + g[out::A_R];
        y[out::SUSPENSION_TRAVEL] = x[st::Y_A] - x[st::Y_R];
        y[out::TIRE_DEFLECTION] = x[st::Y_R] - u[inp::Y_S];
        y[out::TIRE_FORCE] = force + g[out::TIRE_FORCE];
        y[out::WHEEL_LOAD] = force + g[out::WHEEL_LOAD];
        // F_B's spring and damper act on the travel and its rate (C has ±k on y_A, y_R and ±d on v_A, v_R).
        let f_b =
            c[(out::F_B, st::Y_A)] * (x[st::Y_A] - x[st::Y_R]) + c[(out::F_B, st::V_A)] * (x[st::V_A] - x[st::V_R]);
        y[out::F_B] = (f_b + u[inp::F_A]) + g[out::F_B];
        y
    }

    /// dy/dt = C ẋ + D u̇ + F ü, given u and its first two time derivatives.
    pub fn output_rate(&self, x: &State, u: &[Input; 3]) -> Output {
        self.c * self.derivative(x, &u[0], &u[1]) + self.d * u[1] + self.f * u[2]
    }

    /// d²y/dt² = C ẍ + D ü + F u⃛ with ẍ = A ẋ + B u̇ + E ü, given u and its
    /// first three time derivatives.
    pub fn output_acceleration(&self, x: &State, u: &[Input; 4]) -> Output {
        let xdd = self.a * self.derivative(x, &u[0], &u[1]) + self.b * u[1] + self.e * u[2];
        self.c * xdd + self.d * u[2] + self.f * u[3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equations_of_motion_match_the_matrices() {
        let p = Parameters { d_R: 30.0, ..Parameters::default() };
        let ss = StateSpace::new(&p);
        let x = State::new(0.01, -0.2, 0.003, 0.5);
        let u = Input::new(0.02, 150.0, 0.0, 0.0);
        let du = Input::new(0.4, -20.0, 0.0, 0.0);
        let (ya, va, yr, vr, ys, fa) = (x[0], x[1], x[2], x[3], u[0], u[1]);
        let f_susp = p.c_A * (ya - yr) + p.d_A * (va - vr);
        let acc_a = (-f_susp + fa) / p.m_A;
        let f_tire = -p.c_R * (yr - ys) - p.d_R * (vr - du[0]);
        let acc_r = (f_susp - fa + f_tire) / p.m_R;
        let dx = ss.derivative(&x, &u, &du);
        let y = ss.output(&x, &u, &du);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
        assert!(close(dx[0], va) && close(dx[1], acc_a) && close(dx[2], vr) && close(dx[3], acc_r), "{dx}");
        assert!(close(y[out::A_A], acc_a) && close(y[out::A_R], acc_r));
        assert!(close(y[out::SUSPENSION_TRAVEL], ya - yr) && close(y[out::TIRE_DEFLECTION], yr - ys));
        assert!(close(y[out::TIRE_FORCE], f_tire));
        // Rates against central differences of the second-order Taylor path
        // (exact for a quadratic, so only rounding remains).
        let dt = 1e-2;
        let at = |t: f64| {
            let ut = u + du * t;
            let xt =
                x + ss.derivative(&x, &u, &du) * t + (ss.a * ss.derivative(&x, &u, &du) + ss.b * du) * (t * t / 2.0);
            ss.output(&xt, &ut, &du)
        };
        let z = Input::zeros();
        let rate = ss.output_rate(&x, &[u, du, z]);
        let acc = ss.output_acceleration(&x, &[u, du, z, z]);
        let fd = (at(dt) - at(-dt)) / (2.0 * dt);
        let fd2 = (at(dt) - 2.0 * at(0.0) + at(-dt)) / (dt * dt);
        for i in 0..NY {
            assert!((rate[i] - fd[i]).abs() <= 1e-9 * (1.0 + rate[i].abs()), "rate {i}: {} vs {}", rate[i], fd[i]);
            assert!((acc[i] - fd2[i]).abs() <= 1e-7 * (1.0 + acc[i].abs()), "acc {i}: {} vs {}", acc[i], fd2[i]);
        }
    }

    #[test]
    fn kinematic_rows_are_the_same_in_every_mode_and_output_is_the_dense_product() {
        let variants = [
            Parameters::default(),
            Parameters::seed(),
            Parameters { tire_lift_off: true, travel_limit: 0.03, c_stop: 2e5, ..Parameters::default() },
            Parameters { body_external: true, tire_lift_off: true, travel_limit: 0.03, ..Parameters::default() },
        ];
        let x = State::new(0.011, -0.23, 0.0037, 0.51);
        let u = Input::new(0.021, 155.0, 0.013, -0.2);
        for p in variants {
            for m in 0..Mode::COUNT {
                let ss = StateSpace::for_mode(&p, Mode::from_index(m));
                for (row, entries) in KINEMATIC_ROWS {
                    for col in 0..NX + NU {
                        let v = if col < NX { ss.c[(row, col)] } else { ss.d[(row, col - NX)] };
                        let expected = entries.iter().find(|(c, _)| *c == col).map_or(0.0, |(_, v)| *v);
                        assert_eq!(v, expected, "mode {m}, row {row}, column {col}");
                    }
                    assert!(ss.f.row(row).iter().all(|v| *v == 0.0) && ss.gy[row] == 0.0, "mode {m}, row {row}");
                }
                for du in [Input::zeros(), Input::new(0.37, -12.0, 0.05, -0.4)] {
                    let dense = ss.c * x + ss.d * u + ss.f * du + ss.gy;
                    let y = ss.output(&x, &u, &du);
                    for i in 0..NY {
                        let tol = 1e-14 * (1.0 + dense[i].abs());
                        assert!((y[i] - dense[i]).abs() <= tol, "mode {m}, output {i}: {} vs {}", y[i], dense[i]);
                    }
                }
            }
        }
    }

    #[test]
    fn an_external_body_follows_its_inputs_and_drives_the_wheel() {
        let p = Parameters { body_external: true, d_R: 30.0, ..Parameters::default() };
        let ss = StateSpace::new(&p);
        let (y_b, v_b, y_r, v_r) = (0.012, -0.3, 0.003, 0.5);
        let x = State::new(y_b, v_b, y_r, v_r);
        let u = Input::new(0.02, 150.0, y_b, v_b);
        let du = Input::new(0.4, -20.0, 0.7, 3.0);
        let dx = ss.derivative(&x, &u, &du);
        let f_susp = p.c_A * (y_b - y_r) + p.d_A * (v_b - v_r);
        let acc_r = (f_susp - 150.0 - p.c_R * (y_r - 0.02) - p.d_R * (v_r - 0.4)) / p.m_R;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
        // The body states move with the inputs' slopes, nothing else.
        assert_eq!((dx[0], dx[1]), (0.7, 3.0));
        assert!(close(dx[2], v_r) && close(dx[3], acc_r), "{dx}");
        let y = ss.output(&x, &u, &du);
        assert!(close(y[out::F_B], -f_susp + 150.0) && close(y[out::A_R], acc_r), "{y}");
        assert_eq!(y[out::A_A], 3.0);
        // The bump stop adds its force to F_B and to the wheel.
        let p = Parameters { travel_limit: 0.005, c_stop: 2e5, ..p };
        let ss = StateSpace::for_mode(&p, Mode { contact: true, stop: Stop::Extension });
        let stop = p.c_stop * (y_b - y_r - p.travel_limit);
        let y = ss.output(&x, &u, &du);
        assert!(close(y[out::F_B], -f_susp + 150.0 - stop), "{}", y[out::F_B]);
        assert!(close(ss.derivative(&x, &u, &du)[3], acc_r + stop / p.m_R));
    }

    #[test]
    fn wheel_load_is_the_total_tyre_force_and_zero_in_the_air() {
        let p = Parameters { d_R: 30.0, tire_lift_off: true, travel_limit: 0.03, ..Parameters::default() };
        let x = State::new(0.011, -0.23, 0.0037, 0.51);
        let u = Input::new(0.021, 155.0, 0.0, 0.0);
        let du = Input::new(0.37, -12.0, 0.0, 0.0);
        let total = (p.m_A + p.m_R) * p.g;
        // At equilibrium the static load exactly.
        assert_eq!(
            StateSpace::new(&p).output(&State::zeros(), &Input::zeros(), &Input::zeros())[out::WHEEL_LOAD],
            total
        );
        for m in 0..Mode::COUNT {
            let mode = Mode::from_index(m);
            let ss = StateSpace::for_mode(&p, mode);
            let y = ss.output(&x, &u, &du);
            let dynamic = -p.c_R * (x[st::Y_R] - u[inp::Y_S]) - p.d_R * (x[st::V_R] - du[inp::Y_S]);
            if mode.contact {
                assert_eq!(y[out::WHEEL_LOAD], y[out::TIRE_FORCE] + total, "mode {m}");
                assert!((y[out::WHEEL_LOAD] - (total + dynamic)).abs() <= 1e-12 * total, "mode {m}");
            } else {
                assert_eq!(y[out::WHEEL_LOAD].to_bits(), 0.0f64.to_bits(), "mode {m}");
            }
            // Its rates are the tyre force's in contact, 0 in the air.
            let rate = ss.output_rate(&x, &[u, du, Input::zeros()]);
            let expected = if mode.contact { rate[out::TIRE_FORCE] } else { 0.0 };
            assert_eq!(rate[out::WHEEL_LOAD], expected, "mode {m}");
        }
    }

    #[test]
    fn body_fixed_is_the_seed_equation() {
        let p = Parameters::seed();
        let ss = StateSpace::new(&p);
        let x = State::new(0.0, 0.0, 0.01, 0.3);
        let u = Input::new(0.05, 0.0, 0.0, 0.0);
        let dx = ss.derivative(&x, &u, &Input::zeros());
        // m·ÿ = −d·ẏ − c_A·y − c_R·(y − y_S)
        let expected = (-1500.0 * 0.3 - 4000.0 * 0.01 - 36000.0 * (0.01 - 0.05)) / 80.0;
        assert_eq!((dx[0], dx[1]), (0.0, 0.0));
        assert!((dx[3] - expected).abs() < 1e-12, "{} vs {expected}", dx[3]);
    }
}
