//! One FMU instance as a safe state machine: the FMI 2.0 co-simulation call sequence, the
//! variables, and the cyber layer it steps. `exports` turns C calls into these methods.

use sdmg_agent::time::{Instant, Span};
use sdmg_sim::scenario::Scenario;
use sdmg_sim::{CyberLayer, DerMode};

use crate::variables::{Causality, DerVar, RunVar, Type, Var};

/// Why a call was refused; its text goes to the importer's logger.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct Refused(pub String);

fn refuse<T>(message: impl Into<String>) -> Result<T, Refused> {
    Err(Refused(message.into()))
}

/// Where the instance is in the FMI 2.0 co-simulation state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    /// After `fmi2Instantiate` (and `fmi2SetupExperiment`): inputs and the seed may be set.
    Instantiated,
    /// After `fmi2EnterInitializationMode`: the layer exists at t = 0.
    Initialization,
    /// After `fmi2ExitInitializationMode`: `fmi2DoStep` advances.
    Stepping,
    /// After `fmi2Terminate`: values may be read.
    Terminated,
    /// A panic inside the FMU (a bug): only `fmi2Reset` and `fmi2FreeInstance` are left.
    Failed,
}

/// (decided, takeovers) of a period record.
fn summary_of(p: Option<&sdmg_sim::summary::Period>) -> (bool, usize) {
    p.map_or((false, 0), |p| (p.agreed.is_some(), p.takeovers.len()))
}

/// One instance of the FMU.
pub struct Instance {
    scenario: Scenario,
    state: State,
    /// The layer, from `fmi2EnterInitializationMode` on.
    layer: Option<CyberLayer>,
    /// The layer for the scenario's own seed, kept for the inputs' start values and for a
    /// quick initialization when the seed is not changed.
    fresh: Option<CyberLayer>,
    seed: u64,
    /// By DER, the inputs last set: voltage [V] and current [A].
    v: Vec<f64>,
    i: Vec<f64>,
    start_v: Vec<f64>,
    start_i: Vec<f64>,
    /// Some input was set: the importer's values prime the agents, not the start values.
    inputs_set: bool,
}

impl Instance {
    /// An instance of `scenario` (already validated).
    pub fn new(scenario: Scenario) -> Result<Instance, Refused> {
        let layer = CyberLayer::new(scenario.clone())
            .map_err(|e| Refused(format!("the scenario cannot be run: {e}")))?;
        let (start_v, start_i) = (
            layer.start_voltage().to_vec(),
            layer.start_current().to_vec(),
        );
        Ok(Instance {
            seed: scenario.seed,
            scenario,
            state: State::Instantiated,
            layer: None,
            fresh: Some(layer),
            v: start_v.clone(),
            i: start_i.clone(),
            start_v,
            start_i,
            inputs_set: false,
        })
    }

    pub fn state(&self) -> State {
        self.state
    }

    pub fn fail(&mut self) {
        self.state = State::Failed;
    }

    fn ders(&self) -> usize {
        self.scenario.ders.len()
    }

    fn expect(&self, allowed: &[State], call: &str) -> Result<(), Refused> {
        if allowed.contains(&self.state) {
            return Ok(());
        }
        refuse(format!(
            "{call} is not allowed {}",
            match self.state {
                State::Instantiated => "before fmi2EnterInitializationMode",
                State::Initialization => "in initialization mode",
                State::Stepping => "after fmi2ExitInitializationMode",
                State::Terminated => "after fmi2Terminate",
                State::Failed => "after an internal error; call fmi2Reset or fmi2FreeInstance",
            }
        ))
    }

    /// `fmi2SetupExperiment`: the scenario's time starts at 0; a stop time is accepted as
    /// it is (the events past the scenario's duration simply do not exist).
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Refused> {
        self.expect(&[State::Instantiated], "fmi2SetupExperiment")?;
        if start != 0.0 {
            return refuse(format!(
                "startTime = {start} s: the scenario's time starts at 0 s"
            ));
        }
        if let Some(stop) = stop
            && (stop.is_nan() || stop < 0.0)
        {
            return refuse(format!("stopTime = {stop} s is before startTime = 0 s"));
        }
        Ok(())
    }

    /// `fmi2EnterInitializationMode`: the layer at t = 0 with the seed set.
    pub fn enter_initialization(&mut self) -> Result<(), Refused> {
        self.expect(&[State::Instantiated], "fmi2EnterInitializationMode")?;
        let layer = match self.fresh.take() {
            Some(layer) if self.seed == self.scenario.seed => layer,
            _ => {
                let mut s = self.scenario.clone();
                s.seed = self.seed;
                CyberLayer::new(s)
                    .map_err(|e| Refused(format!("the scenario cannot be run: {e}")))?
            }
        };
        self.use_layer(layer);
        self.state = State::Initialization;
        Ok(())
    }

    /// Steps `layer` from now on; inputs the importer has not set start at its operating
    /// point (another seed draws other capacities, so another point).
    fn use_layer(&mut self, layer: CyberLayer) {
        if !self.inputs_set {
            self.v.copy_from_slice(layer.start_voltage());
            self.i.copy_from_slice(layer.start_current());
        }
        self.layer = Some(layer);
    }

    /// `fmi2ExitInitializationMode`: every agent primed at the inputs set so far.
    pub fn exit_initialization(&mut self) -> Result<(), Refused> {
        self.expect(&[State::Initialization], "fmi2ExitInitializationMode")?;
        let layer = self.layer.as_mut().expect("a layer in initialization mode");
        layer
            .prime(&self.v, &self.i)
            .map_err(|e| Refused(format!("the inputs at initialization: {e}")))?;
        self.state = State::Stepping;
        Ok(())
    }

    /// `fmi2DoStep` from `t` over `h`, which must be T^pc and continue the last step; returns
    /// what happened at the tertiary level, for the log.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Vec<String>, Refused> {
        self.expect(&[State::Stepping], "fmi2DoStep")?;
        let layer = self.layer.as_mut().expect("a layer when stepping");
        let period = layer.primary_period();
        // The importer's seconds on the nanosecond grid of the agents' clock, once.
        let step = Span::period(period);
        if Span::from_secs(h) != step {
            return refuse(format!(
                "communicationStepSize = {h} s: this FMU steps by T^pc = {period} s only \
                 (the scenario's [control] primary_period)"
            ));
        }
        let now = layer.time();
        // An importer that sums its steps in floating point drifts from k·T^pc: a point
        // within half a step of the next step's instant is that step.
        let (at, next) = (Instant::from_secs(t), layer.now());
        let off = at.span_since(next).max(next.span_since(at));
        if t.is_nan() || off.nanos() > step.nanos() / 2 {
            return refuse(format!(
                "currentCommunicationPoint = {t} s, but the FMU is at {now} s \
                 (it cannot go back or skip)"
            ));
        }
        let before = (layer.periods().len(), summary_of(layer.periods().last()));
        layer
            .step(&self.v, &self.i)
            .map_err(|e| Refused(format!("at t = {now} s: {e}")))?;
        let mut events = Vec::new();
        let (decided, takeovers) = if layer.periods().len() != before.0 {
            events.push(format!(
                "t = {now} s: tertiary period {} starts",
                layer.periods().len()
            ));
            (false, 0)
        } else {
            before.1
        };
        if let Some(p) = layer.periods().last() {
            if p.agreed.is_some() && !decided {
                let vsc = p.decision.as_ref().map(|d| &d.vsc);
                events.push(format!(
                    "t = {now} s: period {} decided, views agreed: {}, voltage sources {vsc:?}",
                    p.index + 1,
                    p.agreed == Some(true),
                ));
            }
            if let Some(new) = p.takeovers.get(takeovers..).filter(|n| !n.is_empty()) {
                events.push(format!("t = {now} s: watchdog takeover by DER {new:?}"));
            }
        }
        Ok(events)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), Refused> {
        self.expect(&[State::Initialization, State::Stepping], "fmi2Terminate")?;
        // The running period ends here: its J^sc becomes the output `j_sc`.
        if let Some(layer) = self.layer.as_mut() {
            layer.finish();
        }
        self.state = State::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to just instantiated, inputs and seed at their start values.
    pub fn reset(&mut self) {
        self.layer = None;
        self.seed = self.scenario.seed;
        self.v.clone_from(&self.start_v);
        self.i.clone_from(&self.start_i);
        self.inputs_set = false;
        self.state = State::Instantiated;
    }

    /// The time of the next step [s] (0 before initialization).
    pub fn time(&self) -> f64 {
        self.layer.as_ref().map_or(0.0, |l| l.time())
    }

    fn var(&self, vr: u32, ty: Type) -> Result<Var, Refused> {
        let Some(var) = Var::from_value_reference(vr, self.ders()) else {
            return refuse(format!("unknown value reference {vr}"));
        };
        if var == Var::Run(RunVar::Seed) && i32::try_from(self.scenario.seed).is_err() {
            return refuse(format!("unknown value reference {vr}"));
        }
        if var.spec().ty != ty {
            return refuse(format!(
                "value reference {vr} ({}) is {:?}, not {ty:?}",
                var.name(&self.scenario),
                var.spec().ty
            ));
        }
        Ok(var)
    }

    /// The layer, for reading outputs.
    fn outputs(&self, var: Var) -> Result<&CyberLayer, Refused> {
        match &self.layer {
            Some(layer) if self.state != State::Failed => Ok(layer),
            _ => refuse(format!(
                "{} has no value before fmi2EnterInitializationMode",
                var.name(&self.scenario)
            )),
        }
    }

    pub fn get_real(&self, vr: u32) -> Result<f64, Refused> {
        let var = self.var(vr, Type::Real)?;
        if let Var::Der(u, k @ (DerVar::V | DerVar::I)) = var {
            return Ok(if k == DerVar::V { self.v[u] } else { self.i[u] });
        }
        let layer = self.outputs(var)?;
        Ok(match var {
            Var::Der(u, DerVar::ICmd) => layer.commands()[u],
            Var::Der(u, DerVar::VStar) => layer.voltage_reference(u).unwrap_or(self.v[u]),
            Var::Der(u, DerVar::Capacity) => layer.capacity(u),
            Var::Run(RunVar::JSc) => layer
                .periods()
                .iter()
                .rev()
                .find_map(|p| p.j_sc)
                .unwrap_or(0.0),
            Var::Run(RunVar::JCq) => layer
                .periods()
                .last()
                .map_or(0.0, |p| p.decision.as_ref().map_or(p.j_cq, |d| d.j_cq)),
            _ => unreachable!("a real output"),
        })
    }

    pub fn get_integer(&self, vr: u32) -> Result<i32, Refused> {
        let var = self.var(vr, Type::Integer)?;
        if var == Var::Run(RunVar::Seed) {
            return Ok(self.seed as i32);
        }
        let layer = self.outputs(var)?;
        let count = |n: usize| i32::try_from(n).unwrap_or(i32::MAX);
        Ok(match var {
            Var::Der(u, DerVar::Mode) => layer.mode(u).code(),
            Var::Run(RunVar::Period) => count(layer.periods().len()),
            Var::Run(RunVar::VscCount) => count(
                (0..self.ders())
                    .filter(|&u| layer.mode(u) == DerMode::Vsc)
                    .count(),
            ),
            Var::Run(RunVar::Takeovers) => {
                count(layer.periods().last().map_or(0, |p| p.takeovers.len()))
            }
            Var::Run(RunVar::Decisions) => count(
                layer
                    .periods()
                    .iter()
                    .filter(|p| p.agreed.is_some())
                    .count(),
            ),
            _ => unreachable!("an integer output"),
        })
    }

    pub fn get_boolean(&self, vr: u32) -> Result<bool, Refused> {
        let var = self.var(vr, Type::Boolean)?;
        let layer = self.outputs(var)?;
        Ok(layer
            .periods()
            .iter()
            .rev()
            .find_map(|p| p.agreed)
            .unwrap_or(false))
    }

    /// Refuses what [`Instance::set_real`] would refuse, changing nothing.
    pub fn check_set_real(&self, vr: u32, value: f64) -> Result<(), Refused> {
        self.settable_real(vr, value).map(|_| ())
    }

    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<(), Refused> {
        let (u, k) = self.settable_real(vr, value)?;
        if k == DerVar::V {
            self.v[u] = value;
        } else {
            self.i[u] = value;
        }
        self.inputs_set = true;
        Ok(())
    }

    fn settable_real(&self, vr: u32, value: f64) -> Result<(usize, DerVar), Refused> {
        let var = self.var(vr, Type::Real)?;
        let Var::Der(u, k @ (DerVar::V | DerVar::I)) = var else {
            return refuse(format!(
                "{} is an output: it cannot be set",
                var.name(&self.scenario)
            ));
        };
        self.expect(
            &[State::Instantiated, State::Initialization, State::Stepping],
            "setting an input",
        )?;
        if !value.is_finite() {
            return refuse(format!(
                "{} = {value}: an input is a finite number",
                var.name(&self.scenario)
            ));
        }
        Ok((u, k))
    }

    /// Refuses what [`Instance::set_integer`] would refuse, changing nothing.
    pub fn check_set_integer(&self, vr: u32, value: i32) -> Result<(), Refused> {
        self.settable_seed(vr, value).map(|_| ())
    }

    pub fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), Refused> {
        let seed = self.settable_seed(vr, value)?;
        if self.state == State::Initialization && seed != self.seed {
            // The first period's capacities depend on it: the layer starts again.
            let mut s = self.scenario.clone();
            s.seed = seed;
            let layer = CyberLayer::new(s)
                .map_err(|e| Refused(format!("the scenario cannot be run: {e}")))?;
            self.use_layer(layer);
        }
        self.seed = seed;
        Ok(())
    }

    fn settable_seed(&self, vr: u32, value: i32) -> Result<u64, Refused> {
        let var = self.var(vr, Type::Integer)?;
        if var.spec().causality != Causality::Parameter {
            return refuse(format!(
                "{} is an output: it cannot be set",
                var.name(&self.scenario)
            ));
        }
        self.expect(
            &[State::Instantiated, State::Initialization],
            "setting the seed",
        )?;
        u64::try_from(value).map_err(|_| Refused(format!("seed = {value}: a seed is not negative")))
    }
}
