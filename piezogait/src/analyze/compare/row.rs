//! One column of the comparison table, as the runs give it and shards carry it.

use serde::{Deserialize, Serialize};

/// One column of the table. Its numbers may be NaN (a figure a run did not give), written
/// as JSON null: read back (from a shard) as NaN, so a merge writes the same files.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    pub controller: String,
    pub scenario: String,
    #[serde(deserialize_with = "nan_if_null")]
    pub sample_period_ms: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub switches_per_iteration: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub position_error: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub sensing_uw: f64,
    /// The sensing circuit's power while it runs at the controller's sample period (2.31):
    /// what Tables 5.1/5.2 list as sensing power.
    #[serde(deserialize_with = "nan_if_null")]
    pub sensing_while_on_uw: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub driving_uw: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub actuator_uw: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub total_uw: f64,
    /// Energy through the last motion (the 20th or 100th), µJ.
    #[serde(deserialize_with = "nan_if_null")]
    pub energy_uj: f64,
    pub iterations: u64,
    pub trajectory_hash: String,
}

/// A number, or NaN where JSON has null (how serde_json writes a NaN).
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}
