//! The healthy bystander: a closed loop stepped between misuse cases, which must end equal to an
//! undisturbed run.

use crate::abi::{self, Instance, Log, ERROR, OK};

/// A plant and a controller in closed loop (Gauss–Seidel, plant first), stepped between misuse
/// cases. Its plant states after every step are recorded.
pub struct Healthy {
    plant: Instance<'static>,
    controller: Instance<'static>,
    /// Time.
    pub t: f64,
    /// Plant states after each step.
    pub trace: Vec<Vec<f64>>,
}

/// The Error and Fatal messages in `logs`.
pub fn error_messages(logs: &[&Log]) -> Vec<String> {
    logs.iter()
        .flat_map(|l| l.records())
        .filter(|r| r.status >= ERROR)
        .map(|r| r.message)
        .collect()
}

/// Communication step of the bystander.
pub const H: f64 = 0.02;

impl Healthy {
    /// Instantiate and initialize both units.
    pub fn new(name: &str) -> Healthy {
        let (p, c) = (abi::plant(), abi::controller());
        let plant = p.instantiate(&format!("{name}-plant"));
        let controller = c.instantiate(&format!("{name}-controller"));
        assert_eq!(plant.initialize(), OK);
        assert_eq!(controller.initialize(), OK);
        Healthy {
            plant,
            controller,
            t: 0.0,
            trace: Vec::new(),
        }
    }

    /// One closed-loop step.
    pub fn step(&mut self) {
        let (p, c) = (abi::plant(), abi::controller());
        let (s, x) = self.plant.outputs();
        assert_eq!(s, OK);
        let inputs: Vec<u32> = (1..=12).collect();
        assert_eq!(self.controller.set_real(&inputs, &x), OK);
        let (s, u) =
            self.controller
                .get_real(&[c.vr("thrust"), c.vr("stern_plane"), c.vr("rudder")]);
        assert_eq!(s, OK);
        assert_eq!(
            self.plant
                .set_real(&[p.vr("thrust"), p.vr("stern_plane"), p.vr("rudder")], &u),
            OK
        );
        assert_eq!(
            self.plant.do_step(self.t, H),
            OK,
            "{:?}",
            self.plant.messages()
        );
        assert_eq!(
            self.controller.do_step(self.t, H),
            OK,
            "{:?}",
            self.controller.messages()
        );
        self.t += H;
        let (s, x) = self.plant.outputs();
        assert_eq!(s, OK);
        self.trace.push(x);
    }

    /// Error or fatal messages the bystander received (there must be none).
    pub fn errors(&self) -> Vec<String> {
        error_messages(&[&self.plant.log, &self.controller.log])
    }

    /// An undisturbed run of `n` steps.
    pub fn reference(n: usize) -> Vec<Vec<f64>> {
        let mut h = Healthy::new("reference");
        for _ in 0..n {
            h.step();
        }
        h.trace
    }
}

// ---------------------------------------------------------------------------------------------
