//! Forward kinematics: the placement of every body and of the tip in the root frame.

use super::data::Data;
use super::model::Model;
use super::spatial::Se3;

/// Fills `data.li_m_i`, `data.o_m_i` and `data.o_m_tip` for configuration `q`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.nv();
    debug_assert_eq!(q.len(), n);
    let mut parent = Se3::IDENTITY;
    for (i, joint) in model.joints.iter().enumerate() {
        let x = joint.transform(q[i]);
        data.li_m_i[i] = x;
        parent = parent.compose(&x);
        data.o_m_i[i] = parent;
    }
    data.o_m_tip = frame_placement(model, data, &model.tip);
}

/// Placement in the root frame of a frame of the model, from the body placements of the
/// last [`forward_kinematics`] call.
pub fn frame_placement(_model: &Model, data: &Data, frame: &super::model::Frame) -> Se3 {
    match frame.body {
        Some(b) => data.o_m_i[b].compose(&frame.placement),
        None => frame.placement,
    }
}
