//! A selection of the packaged units' outputs, in an order unlike their value references,
//! records exactly the values of the full recording (the master lays the recorded outputs
//! out in value-reference order and gathers them in column order).

mod common;

use runner::{connect_by_name, Master, Trajectory, Unit};

fn mission(selection: Option<&[&str]>) -> Option<Trajectory> {
    let plant = Unit::load(&common::packaged("auv_plant")?, "plant").unwrap();
    let controller = Unit::load(&common::packaged("auv_controller")?, "controller").unwrap();
    let connections = connect_by_name(&plant, &controller);
    let mut master = Master::new(vec![plant, controller], connections).unwrap();
    if let Some(columns) = selection {
        master.record(columns).unwrap();
    }
    let mut rec = master.trajectory();
    master.run(0.0, 20.0, 0.02, &mut rec).unwrap();
    Some(rec)
}

#[test]
fn a_selection_out_of_value_reference_order_records_the_full_recordings_values() {
    let _s = common::serial();
    let Some(full) = mission(None) else { return };
    // Unconnected outputs of the controller in descending and mixed value-reference order,
    // between connected ones of both units.
    let selection = [
        "controller.vertical_error",
        "controller.z_ref",
        "plant.z",
        "controller.cross_track_error",
        "controller.x_ref",
        "controller.rudder",
        "controller.along_track_error",
        "controller.y_ref",
        "plant.x",
    ];
    let part = mission(Some(&selection)).unwrap();
    assert_eq!(part.columns, selection);
    assert_eq!(part.time, full.time);
    for name in selection {
        let bits = |t: &Trajectory| -> Vec<u64> {
            t.column(name)
                .unwrap()
                .iter()
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(&part), bits(&full), "{name}");
    }
}
