//! The CLI's error: what went wrong, and which exit code says so.

use std::fmt;

/// A failure the user sees as one message on stderr.
#[derive(Debug)]
pub enum CliError {
    /// Bad input (scenario file, flags, parameters): exit code 2.
    Input(String),
    /// The run itself failed (I/O on output files, numerical blow-up): exit code 1.
    Run(String),
    /// The run completed, but at some point no DER was online (every one had tripped), so
    /// the grid had no source: exit code 3. The outputs are complete.
    NoSource(String),
}

impl CliError {
    pub fn input(msg: impl fmt::Display) -> Self {
        CliError::Input(msg.to_string())
    }

    pub fn run(msg: impl fmt::Display) -> Self {
        CliError::Run(msg.to_string())
    }

    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Run(_) => 1,
            CliError::NoSource(_) => 3,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) | CliError::Run(m) | CliError::NoSource(m) => f.write_str(m),
        }
    }
}

impl From<sdmg_sim::scenario::ScenarioError> for CliError {
    /// The one-line message, then the offending source line with a caret under the column.
    fn from(e: sdmg_sim::scenario::ScenarioError) -> Self {
        match e.snippet() {
            Some(snippet) => CliError::Input(format!("{e}\n{snippet}")),
            None => CliError::input(e),
        }
    }
}

pub type Result<T> = std::result::Result<T, CliError>;
