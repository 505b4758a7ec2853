//! The blueprint a recording opens on: the robot in 3D beside leg 0's joint time series, power
//! and errors below them, and the event log; a single-joint run gets the time series only.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView,
    TextLogView, TimePanel, TimeSeriesView, Vertical,
};

use crate::frame::SIM_TIME;

/// The layout for a robot run (`robot`) or a single-joint run.
pub fn blueprint(robot: bool) -> Blueprint {
    let series: Vec<ContainerLike> = vec![
        // All 12 joints' four series in one plot are unreadable: open on leg 0 (the others
        // are one click away in the blueprint panel, under `joints/`).
        TimeSeriesView::new("leg 0 joints: angle vs target, input, edges, samples (rad, 0..1)")
            .with_origin("joints/leg0")
            .into(),
        Horizontal::new([
            TimeSeriesView::new("power (µW)")
                .with_origin("power")
                .into(),
            TimeSeriesView::new("error per iteration")
                .with_origin("errors")
                .into(),
        ])
        .into(),
        TextLogView::new("disturbances and injections")
            .with_origin("events")
            .into(),
    ];
    let right = Vertical::new(series).with_row_shares([3.0, 2.0, 1.0]);
    let root: ContainerLike = if robot {
        Horizontal::new([
            Spatial3DView::new("robot (mm)").with_origin("world").into(),
            right.into(),
        ])
        .with_column_shares([3.0, 2.0])
        .into()
    } else {
        right.into()
    };
    Blueprint::new(root)
        .with_time_panel(
            TimePanel::new()
                .with_timeline(SIM_TIME)
                .with_state(PanelState::Collapsed),
        )
        // The views get the room; both side panels open with one click.
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_auto_views(false)
}
