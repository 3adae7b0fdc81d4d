//! Marker positions computed directly from the reference tables (models/reference/*.tsv) with
//! the recursion written in the tables' README, independently of the library's code path
//! (its model files, builder, expression parser and kinematics), agree with the library.

use std::collections::HashMap;

use mko_core::{forward_kinematics, update_markers, Data};
use mko_tests::{model, random_q, repo, rng};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

struct Row {
    name: String,
    parent: String,
    revolute: bool,
    axis: Vector3<f64>,
    offset: Vector3<f64>,
    fixed: Option<(Vector3<f64>, f64)>,
}

fn v3(s: &str) -> Vector3<f64> {
    let v: Vec<f64> = s.split_whitespace().map(|x| x.parse().unwrap()).collect();
    Vector3::new(v[0], v[1], v[2])
}

fn table(name: &str) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(repo().join("models/reference").join(name)).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .skip(1)
        .map(|l| l.split('\t').map(String::from).collect())
        .collect()
}

fn rot(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(*axis), angle).into_inner()
}

/// The scapula-on-ellipsoid dependencies, written from the README's formulas.
fn dependent(name: &str, q: &HashMap<String, f64>) -> Option<f64> {
    let side = name.chars().next()?;
    let theta = |s: char| q[&format!("{s}ScapuloThoracic_J4")];
    let phi = |s: char| q[&format!("{s}ScapuloThoracic_J5")];
    let sign = if side == 'R' { 1.0 } else { -1.0 };
    match &name[1..] {
        "ScapuloThoracic_J1" => Some(-0.07 * theta(side).cos() * phi(side).cos()),
        "ScapuloThoracic_J2" => Some(0.15 * theta(side).sin()),
        "ScapuloThoracic_J3" => Some(sign * 0.07 * theta(side).cos() * phi(side).sin()),
        _ => None,
    }
}

fn reference_markers(file: &str, q_named: &HashMap<String, f64>) -> HashMap<String, Vector3<f64>> {
    let rows: Vec<Row> = table(&format!("{file}.joints.tsv"))
        .iter()
        .map(|f| Row {
            name: f[0].clone(),
            parent: f[1].clone(),
            revolute: f[2] == "revolute",
            axis: v3(&f[3]),
            offset: v3(&f[4]),
            fixed: f.get(9).map(|s| s.trim()).filter(|s| !s.is_empty()).map(|a| (v3(a), f[10].trim().parse().unwrap())),
        })
        .collect();
    let mut q = q_named.clone();
    for r in &rows {
        if let Some(v) = dependent(&r.name, q_named) {
            q.insert(r.name.clone(), v);
        }
    }
    // rows are listed parents first; walk them in order
    let mut pose: HashMap<String, (Vector3<f64>, Matrix3<f64>)> = HashMap::new();
    pose.insert("ground".into(), (Vector3::zeros(), Matrix3::identity()));
    for r in &rows {
        let (pi, ri) = pose[&r.parent];
        let qj = q[&r.name];
        let (p, mut rj) = if r.revolute {
            (pi + ri * r.offset, ri * rot(&r.axis, qj))
        } else {
            (pi + ri * (r.offset + qj * r.axis.normalize()), ri)
        };
        if let Some((a, ang)) = &r.fixed {
            rj *= rot(a, *ang);
        }
        pose.insert(r.name.clone(), (p, rj));
    }
    table(&format!("{file}.markers.tsv"))
        .iter()
        .map(|f| {
            let (p, r) = pose[&f[1]];
            (f[0].clone(), p + r * v3(&f[2]))
        })
        .collect()
}

fn compare(name: &str, seed: u64) {
    let m = model(name);
    let mut data = Data::new(&m);
    let mut r = rng(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let q = random_q(&m, &mut r);
        forward_kinematics(&m, &mut data, &q);
        update_markers(&m, &mut data);
        let named: HashMap<String, f64> =
            m.independent_names().iter().map(|s| s.to_string()).zip(q.iter().copied()).collect();
        let reference = reference_markers(name, &named);
        assert_eq!(reference.len(), m.markers().len());
        for (i, mk) in m.markers().iter().enumerate() {
            worst = worst.max((reference[&mk.name] - data.markers[i]).norm());
        }
    }
    assert!(worst <= 1e-12, "{name}: largest marker difference {worst:e} m");
}

#[test]
fn fullbody47_matches_the_table_recursion() {
    compare("fullbody47", 11);
}

#[test]
fn upperlimb67_matches_the_table_recursion() {
    compare("upperlimb67", 12);
}

#[test]
fn counts_match_the_paper() {
    let f = model("fullbody47");
    assert_eq!((f.coordinates().len(), f.nq(), f.markers().len(), f.loops().len()), (47, 47, 40, 0));
    let u = model("upperlimb67");
    assert_eq!(
        (u.coordinates().len(), u.nq(), u.markers().len(), u.loops().len(), u.loop_equations()),
        (67, 61, 34, 4, 24)
    );
}
