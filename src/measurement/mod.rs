//! Measurement: the jig plate and test plan, the error scenario, ball-bar simulation of each
//! procedure, and trace files.

pub mod ballbar;
pub mod capture;
pub mod circle;
pub mod folder;
pub mod gcode;
pub mod plan;
pub mod rng;
pub mod scenario;
pub mod scheme;
pub mod trace_checks;
pub mod trace_csv;
pub mod trace_match;
pub mod traces;

pub use ballbar::{SamplingOptions, SimulationError, simulate};
pub use plan::{Direction, ResolvedTest, TestPlan};
pub use scenario::Scenario;
pub use scheme::Scheme;
pub use traces::{Trace, TraceSet, read_trace_set, write_trace_set};
