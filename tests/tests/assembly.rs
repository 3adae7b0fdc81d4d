//! Assembly closes every loop of the upper-limb model within limits.

use mko_core::solve::assemble::{assemble, AssemblySettings};
use mko_core::{compute_loop_residuals, forward_kinematics, Data, RotationForm};
use mko_tests::{model, rng};
use rand::Rng;

#[test]
fn assembled_upperlimb_closes_every_loop() {
    let m = model("upperlimb67");
    let mut data = Data::new(&m);
    let (lo, hi) = m.independent_limits();
    // at the defaults the shoulder loops are open (method.md)
    forward_kinematics(&m, &mut data, &m.independent_defaults());
    compute_loop_residuals(&m, &mut data, RotationForm::Diagonal);
    let open = data.loop_residual.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(open > 1e-2, "expected open loops at the defaults, got {open}");
    let mut r = rng(5);
    for trial in 0..30 {
        let guess: Vec<f64> = if trial == 0 {
            m.independent_defaults()
        } else {
            m.independent_defaults()
                .iter()
                .enumerate()
                .map(|(k, v)| (v + r.random_range(-0.3..0.3)).clamp(lo[k], hi[k]))
                .collect()
        };
        let a = assemble(&m, &mut data, &guess, &AssemblySettings::default());
        assert!(a.converged, "trial {trial}: residual {:e}", a.max_residual);
        forward_kinematics(&m, &mut data, &a.q);
        compute_loop_residuals(&m, &mut data, RotationForm::Diagonal);
        let worst = data.loop_residual.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(worst <= 1e-10, "trial {trial}: loop residual {worst:e}");
        for k in 0..m.nq() {
            assert!(a.q[k] >= lo[k] && a.q[k] <= hi[k], "coordinate {k} outside its limits");
        }
    }
}
