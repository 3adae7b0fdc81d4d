use mko_core::io::load_model;
use mko_core::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let m = load_model(&args[1]).unwrap();
    let mut d = Data::new(&m);
    let q0 = m.independent_defaults();
    let q: Vec<f64> = q0.iter().enumerate().map(|(k, v)| v + 0.1 * ((k as f64) * 1.7).sin()).collect();
    let q = assemble::assemble(&m, &mut d, &q, &Default::default()).q;
    forward_kinematics(&m, &mut d, &q);
    update_markers(&m, &mut d);
    compute_marker_jacobian(&m, &mut d);
    compute_loop_residuals(&m, &mut d, RotationForm::Skew);
    compute_loop_jacobian(&m, &mut d, RotationForm::Skew);
    let nm = d.marker_jacobian.nrows();
    let nl = d.loop_jacobian.nrows();
    let mut j = nalgebra::DMatrix::zeros(nm + nl, m.nq());
    j.rows_mut(0, nm).copy_from(&d.marker_jacobian);
    j.rows_mut(nm, nl).copy_from(&(d.loop_jacobian.clone() * 10.0));
    let svd = j.clone().svd(true, true);
    let mut sv: Vec<(f64, usize)> = svd.singular_values.iter().copied().enumerate().map(|(i, s)| (s, i)).collect();
    sv.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    let names = m.independent_names();
    for &(s, i) in &sv[..5] {
        let v = svd.v_t.as_ref().unwrap().row(i);
        let mut comps: Vec<(f64, &str)> = v.iter().map(|x| *x).zip(names.iter().copied()).filter(|(x, _)| x.abs() > 0.1).collect();
        comps.sort_by(|a, b| b.0.abs().partial_cmp(&a.0.abs()).unwrap());
        println!("sigma {s:.3e}: {:?}", comps);
    }
}
