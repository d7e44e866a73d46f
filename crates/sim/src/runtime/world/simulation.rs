//! [`Simulation`]: the co-simulation loop of [`run_partial`] one step at a time, for a caller
//! that drives it to a time, looks at the state, applies an event and goes on (the Python
//! package's stepping API). Stepped to the end, it gives the very rows and summary of
//! [`run_partial`], which is built on it.

use super::*;
use crate::scenario::{Event, ScenarioError};
use crate::summary::Final;

/// A run in progress (see the module doc). Steps are numbered from 0; step `n` goes from
/// `n·T^pc` to `(n + 1)·T^pc`, and the run ends after `round(duration / T^pc)` of them.
pub struct Simulation {
    world: World,
    /// The next step.
    n: u64,
    total: u64,
    /// h = T^pc, the step.
    h: Span,
    per_tertiary: u64,
    per_secondary: u64,
    /// A row every `record` steps.
    record: u64,
    /// Why the run stopped, once it has.
    failure: Option<RunError>,
    /// The events applied so far by [`Simulation::apply`], in order.
    applied: Vec<Event>,
    /// The scenario with the applied events appended (what they are validated against).
    extended: Scenario,
}

impl Simulation {
    /// The run of `scenario` at t = 0, before its first step.
    pub fn new(scenario: &Scenario, options: &Options) -> Result<Simulation, RunError> {
        let world = World::new(Arc::new(scenario.clone()))?;
        let h = scenario.control.primary_period;
        Ok(Simulation {
            world,
            n: 0,
            total: (scenario.run.duration / h).round() as u64,
            h: Span::period(h),
            per_tertiary: scenario.control.primary_per_tertiary().max(1),
            per_secondary: scenario.control.primary_per_secondary().max(1),
            record: ((options.record_every / h).round() as u64).max(1),
            failure: None,
            applied: Vec::new(),
            extended: scenario.clone(),
        })
    }

    pub fn scenario(&self) -> &Scenario {
        &self.world.scenario
    }

    /// Steps done.
    pub fn steps(&self) -> u64 {
        self.n
    }

    /// Steps of the whole run.
    pub fn total_steps(&self) -> u64 {
        self.total
    }

    /// The rows a sink gets from here to the end of a run that completes: one every
    /// `record_every` and the last one (what [`Columns::reserve`] makes room for).
    ///
    /// [`Columns::reserve`]: crate::series::columns::Columns::reserve
    pub fn rows_left(&self) -> u64 {
        let multiples = |n: u64| n.div_ceil(self.record);
        multiples(self.total) - multiples(self.n.min(self.total)) + 1
    }

    /// The time reached [s]: `steps · T^pc`.
    pub fn time(&self) -> f64 {
        self.now().secs()
    }

    /// The instant reached: `steps · T^pc`.
    pub fn now(&self) -> Instant {
        self.at(self.n)
    }

    /// The instant of step `n`'s start.
    fn at(&self, n: u64) -> Instant {
        Instant::ZERO + self.h * n
    }

    /// Whether every step is done, or the run stopped on an error.
    pub fn done(&self) -> bool {
        self.n >= self.total || self.failure.is_some()
    }

    /// Why the run stopped early, if it did.
    pub fn failure(&self) -> Option<&RunError> {
        self.failure.as_ref()
    }

    /// The bus names and DER ids that head the time series' columns, in order.
    pub fn columns(&self) -> (Vec<String>, Vec<u32>) {
        let s = &self.world.scenario;
        (
            s.grid.buses.iter().map(|b| b.id.clone()).collect(),
            s.ders.iter().map(|d| d.id).collect(),
        )
    }

    /// One step; rows go to `sink`. A run that has stopped does nothing more.
    pub fn step(&mut self, sink: &mut dyn RowSink) {
        if self.done() {
            return;
        }
        let (n, now, end) = (self.n, self.at(self.n), self.at(self.n + 1));
        let w = &mut self.world;
        w.apply_due(now);
        if n % self.per_tertiary == 0 {
            w.tertiary(n / self.per_tertiary, now);
        }
        w.sample(now);
        // J^sc is taken from the currents of the last secondary period before each period's
        // end (and before the end of the run).
        if n % self.per_tertiary + self.per_secondary >= self.per_tertiary
            || n + self.per_secondary >= self.total
        {
            w.accumulate_currents();
        }
        if n % self.record == 0
            && let Err(e) = w.record(sink, now)
        {
            self.failure = Some(e.into());
            return;
        }
        if let Err(e) = w.step_grid(now) {
            self.failure = Some(diverged(e, end));
            return;
        }
        let extremes = w.track_band();
        if let Some(e) = w.implausible(end, extremes) {
            self.failure = Some(e);
            return;
        }
        self.n += 1;
    }

    /// Steps until the time reached is `t` [s] (to the nearest step), or the end of the run,
    /// or an error. A time already reached does nothing.
    pub fn run_until(&mut self, t: f64, sink: &mut dyn RowSink) {
        let target = if t.is_finite() {
            ((t / self.h.secs()).round().max(0.0) as u64).min(self.total)
        } else {
            self.total
        };
        while self.n < target && !self.done() {
            self.step(sink);
        }
    }

    /// Runs the steps left, writes the last row and closes the last period: the summary of
    /// [`run_partial`], with the failure if the run stopped early.
    pub fn finish(
        mut self,
        sink: &mut dyn RowSink,
        progress: &mut dyn Progress,
    ) -> Result<Summary, Box<RunFailure>> {
        let report_every = (self.total / 100).max(1);
        while !self.done() {
            let n = self.n;
            self.step(sink);
            if n % report_every == 0 && self.failure.is_none() {
                progress.update(n, self.total);
            }
        }
        let end = self.now();
        let w = &mut self.world;
        let mut failure = self.failure;
        if failure.is_some() {
            // The unfinished period's V is the one the run stopped with.
            w.record_end_state();
        } else {
            if let Err(e) = w.record(sink, end) {
                failure = Some(e.into());
            }
            w.close_period();
            progress.update(self.total, self.total);
        }
        if let Err(e) = sink.flush() {
            failure.get_or_insert(e.into());
        }
        let mut summary = w.summary(end);
        match failure {
            None => Ok(summary),
            Some(error) => {
                summary.error = Some(error.to_string());
                Err(Box::new(RunFailure {
                    error,
                    partial: Some(summary),
                }))
            }
        }
    }

    /// The state now: time, bus voltages, DER currents and modes (as the summary's `final`).
    pub fn state(&self) -> Final {
        let now = self.now();
        let mut s = self.world.summary(now).final_state;
        s.time = now.secs();
        s
    }

    /// The periods so far, the last one running (its `j_sc` comes at its end).
    pub fn periods(&self) -> &[Period] {
        &self.world.periods
    }

    /// An event given as the keys of one `[[event]]` table (`at` by default the time
    /// reached), validated as part of the scenario with the events applied so far: the same
    /// rules and messages as in a file. A message's line and column count in `table`'s text
    /// as `toml` writes it (origin `<event>`).
    pub fn event_from_table(&self, mut table: toml::Table) -> Result<Event, ScenarioError> {
        table
            .entry("at")
            .or_insert_with(|| toml::Value::Float(self.time()));
        let own = toml::to_string(&table).unwrap_or_default();
        self.event_from_toml(&own)
    }

    /// An event given as the TOML text of one `[[event]]` table's keys (see
    /// [`Simulation::event_from_table`]; here `at` is required).
    pub fn event_from_toml(&self, text: &str) -> Result<Event, ScenarioError> {
        let origin = "<event>";
        toml::from_str::<toml::Table>(text)
            .map_err(|e| ScenarioError::from_toml(origin, text, &e))?;
        let base = self.extended.to_toml();
        let full = format!("{base}\n[[event]]\n{text}");
        // lines before the event's first key
        let offset = base.matches('\n').count() + 2;
        let scenario = Scenario::from_toml_str(&full, origin)
            .map_err(|e| e.relocated(origin, text, offset))?;
        Ok(scenario
            .events
            .last()
            .cloned()
            .expect("the event just appended"))
    }

    /// Applies `event` (from [`Simulation::event_from_table`]) from its time on, which must
    /// not be before the time reached; the run then goes on as that of the scenario with the
    /// event appended would. A bus-side attack (`interference`) adds a device to the grid and
    /// can only be part of the scenario.
    pub fn apply(&mut self, event: Event) -> Result<(), String> {
        let (now, at) = (self.now(), Instant::from_secs(event.at));
        // An event within half a step of the time reached is at it.
        if at + Span::from_nanos(self.h.nanos() / 2) < now {
            return Err(format!(
                "the event is at t = {} s, before the time reached, {} s",
                event.at,
                now.secs()
            ));
        }
        let index = self.extended.events.len();
        match &event.kind {
            EventKind::Attack(spec) => {
                if matches!(spec, attack::Spec::Interference(_)) {
                    return Err(
                        "an interference event adds a device to the grid: put it in the \
                         scenario's [[event]]s instead"
                            .to_owned(),
                    );
                }
                let w = &mut self.world;
                let s = Arc::clone(&w.scenario);
                let positions = s.positions();
                let ids: Vec<u32> = s.ders.iter().map(|d| d.id).collect();
                let built = spec.build(at, &setup::attack_env(&s, &positions, &ids, index));
                w.attacks.add(built);
                w.jam(now);
            }
            kind => {
                let w = &mut self.world;
                // after every action at the same time or earlier: the file order
                let position =
                    w.next_action + w.schedule[w.next_action..].partition_point(|(t, _)| *t <= at);
                w.schedule.insert(position, (at, kind.clone()));
            }
        }
        self.extended.events.push(event.clone());
        self.applied.push(event);
        Ok(())
    }

    /// The events applied so far.
    pub fn applied(&self) -> &[Event] {
        &self.applied
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::series::columns::Columns;

    fn short(extra: &str) -> Scenario {
        let text = format!(
            "{}\n{extra}",
            crate::scenario::CASE_STUDY.replace("duration = 60.0", "duration = 0.3")
        );
        Scenario::from_toml_str(&text, "short.toml").unwrap()
    }

    fn csv_of(s: &Scenario) -> (String, Summary) {
        let mut out = Vec::new();
        let summary = run(s, &Options { record_every: 1e-3 }, &mut out, &mut |_, _| {}).unwrap();
        (String::from_utf8(out).unwrap(), summary)
    }

    /// `rows_left` counts the rows still to come, whatever the interval and the step reached.
    #[test]
    fn rows_left_are_the_rows_that_come() {
        let s = short("");
        for record_every in [1e-4, 1e-3, 0.0137, 0.3, 1.0] {
            for stop in [0.0, 0.0001, 0.05, 0.1234, 0.3] {
                let mut sim = Simulation::new(&s, &Options { record_every }).unwrap();
                let (buses, ids) = sim.columns();
                let mut cols = Columns::new(buses.len(), ids.len());
                sim.run_until(stop, &mut cols);
                let left = sim.rows_left();
                let before = cols.len();
                sim.finish(&mut cols, &mut |_, _| {}).unwrap();
                assert_eq!(
                    (cols.len() - before) as u64,
                    left,
                    "record_every {record_every}, from {stop} s"
                );
            }
        }
    }

    #[test]
    fn stepped_in_pieces_is_one_run() {
        let s = short("");
        assert_eq!(s.run.duration, 0.3);
        let (csv, summary) = csv_of(&s);
        let mut sim = Simulation::new(&s, &Options { record_every: 1e-3 }).unwrap();
        let (buses, ids) = sim.columns();
        let mut out = Vec::new();
        let mut csv_sink = recorder::Csv::new(&mut out);
        let mut rec = Recorder::new(&mut csv_sink, &buses, &ids);
        // To the nearest step of T^pc = 0.1 ms.
        for (t, steps) in [
            (0.0, 0),
            (0.05, 500),
            (0.1234, 1234),
            (0.2, 2000),
            (0.2, 2000),
        ] {
            sim.run_until(t, &mut rec);
            assert_eq!(sim.steps(), steps, "at {t} s");
            assert_eq!(sim.now(), Instant::from_nanos(steps * 100_000));
        }
        let state = sim.state();
        assert_eq!(state.time, sim.time());
        assert_eq!(state.bus_voltage.0.len(), 1);
        let stepped = sim.finish(&mut rec, &mut |_, _| {}).unwrap();
        drop(rec);
        let out = std::mem::take(csv_sink.into_inner());
        assert_eq!(stepped, summary);
        assert_eq!(String::from_utf8(out).unwrap(), csv);
    }

    #[test]
    fn an_applied_event_is_one_of_the_file() {
        let event = "at = 0.1\nkind = \"load\"\nload = \"pcc\"\npower = 9000.0\n";
        let jam = "at = 0.15\nkind = \"jam\"\ncenter = [150.0, 0.0]\nradius = 30.0\n";
        let trip = "at = 0.2\nkind = \"trip\"\nder = 3\n";
        let s = short(&format!(
            "[[event]]\n{event}\n[[event]]\n{jam}\n[[event]]\n{trip}"
        ));
        let (csv, summary) = csv_of(&s);
        let base = short("");
        let mut sim = Simulation::new(&base, &Options { record_every: 1e-3 }).unwrap();
        let (buses, ids) = sim.columns();
        let mut cols = Columns::new(buses.len(), ids.len());
        sim.run_until(0.05, &mut cols);
        let e = sim.event_from_toml(event).unwrap();
        sim.apply(e).unwrap();
        sim.run_until(0.15, &mut cols);
        let mut table: toml::Table = toml::from_str(jam).unwrap();
        table.remove("at");
        sim.apply(sim.event_from_table(table).unwrap()).unwrap();
        let e = sim.event_from_toml(trip).unwrap();
        sim.apply(e).unwrap();
        let stepped = sim.finish(&mut cols, &mut |_, _| {}).unwrap();
        assert_eq!(stepped, summary);
        // the columns hold the CSV's values
        let rows: Vec<&str> = csv.lines().skip(1).collect();
        assert_eq!(rows.len(), cols.len());
        for (k, row) in rows.iter().enumerate() {
            let fields: Vec<&str> = row.split(',').collect();
            assert_eq!(fields[0].parse::<f64>().unwrap(), cols.time[k]);
            assert_eq!(fields[1].parse::<f64>().unwrap(), cols.voltage[0][k]);
            for (d, col) in cols.current.iter().enumerate() {
                assert_eq!(fields[2 + d].parse::<f64>().unwrap(), col[k]);
            }
            let n = ids.len();
            for (d, col) in cols.modes.iter().enumerate() {
                assert_eq!(
                    fields[2 + n + d],
                    crate::series::MODE_NAMES[col[k] as usize]
                );
            }
        }
        assert!(stepped.final_state.der_mode.get("3") == Some(&"off".to_owned()));
    }

    #[test]
    fn a_bad_event_is_refused_where_it_is_wrong() {
        let sim = Simulation::new(&short(""), &Options::default()).unwrap();
        let e = sim
            .event_from_toml("at = 0.1\nkind = \"trip\"\nder = 42\n")
            .unwrap_err();
        assert_eq!(e.origin(), "<event>");
        assert_eq!(e.line(), Some(3));
        assert_eq!(e.key(), Some("event.der"));
        let e = sim.event_from_toml("at = 0.1\nkind = [").unwrap_err();
        assert_eq!(
            (e.line(), e.kind()),
            (Some(2), crate::scenario::ErrorKind::Syntax)
        );
        let mut sim = sim;
        let mut sink = Columns::new(1, 9);
        sim.run_until(0.1, &mut sink);
        let late = sim
            .event_from_toml("at = 0.05\nkind = \"trip\"\nder = 1\n")
            .unwrap();
        assert!(
            sim.apply(late)
                .unwrap_err()
                .contains("before the time reached")
        );
    }
}
