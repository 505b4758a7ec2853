//! The dissertation's numbers that more than one part of piezogait starts from, named once.

/// HA sample period Ts of the macro-testbed experiment (§3.3.4): 8.3 ms, i.e. 120 Hz; the
/// samples are t_n = n·Ts.
pub const HA_SAMPLE_PERIOD_NS: u64 = 8_300_000;
/// [`HA_SAMPLE_PERIOD_NS`] in seconds.
pub const HA_SAMPLE_PERIOD_S: f64 = HA_SAMPLE_PERIOD_NS as f64 * 1e-9;

/// The SAA switching instants reported as optimal for the MEMS leg (§3.4.3), s after the
/// iteration start; the input starts off (3.40).
pub const SAA_REPORTED_OPTIMUM_S: [f64; 3] = [0.5e-3, 0.89e-3, 1.27e-3];
/// The SAA final time t_f of §3.4.3 (s): the instant whose output y(t_f) is regulated to r.
pub const SAA_FINAL_TIME_S: f64 = 2e-3;
