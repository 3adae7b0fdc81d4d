//! The derived plans of a built [`Model`]: forward kinematics' compact steps, loop ancestors,
//! and the dependency patterns (which independent coordinates move which motion, marker and loop).

use std::collections::BTreeSet;

use super::*;

pub(super) fn derive_patterns(m: &mut Model) {
    m.lower = m.independent.iter().map(|&c| m.coordinates[c].lower).collect();
    m.upper = m.independent.iter().map(|&c| m.coordinates[c].upper).collect();
    m.dependent_coordinates = (0..m.coordinates.len()).filter(|&c| m.coordinates[c].dependency.is_some()).collect();
    m.coupled_motions = (0..m.motions.len())
        .filter(|&k| match m.motions[k].drive {
            Drive::Coordinate(c) => m.coordinates[c].dependency.is_some(),
            Drive::Function { .. } => true,
        })
        .collect();
    // forward kinematics' plan
    let mut frames = Vec::new();
    let mut refer = |f: &Frame| match FrameShape::of(f) {
        FrameShape::Identity => None,
        shape => {
            frames.push(*f);
            Some((frames.len() - 1, shape))
        }
    };
    m.fk_bodies = m
        .bodies
        .iter()
        .map(|b| FkBody {
            parent: b.parent.unwrap_or(0),
            pre: refer(&b.frame_in_parent),
            motions: b.motions.clone(),
            post: refer(&b.post),
        })
        .collect();
    m.fk_frames = frames;
    m.fk_motions = m
        .motions
        .iter()
        .map(|mo| {
            let a = mo.axis;
            let k = (0..3).find(|&k| a[k] == 1.0 && a[(k + 1) % 3] == 0.0 && a[(k + 2) % 3] == 0.0);
            match (mo.kind, k) {
                (MotionKind::Rotation, Some(k)) => FkMotion::Rotate(k),
                (MotionKind::Rotation, None) => FkMotion::RotateGeneral(a),
                (MotionKind::Translation, Some(k)) => FkMotion::Translate(k),
                (MotionKind::Translation, None) => FkMotion::TranslateGeneral(a),
            }
        })
        .collect();
    // common ancestors of loops
    for l in 0..m.loops.len() {
        let (s, p) = (m.loops[l].shadow, m.loops[l].node_body);
        let mut a = s;
        while !m.is_ancestor(a, p) {
            a = m.bodies[a].parent.unwrap();
        }
        m.loops[l].ancestor = a;
    }
    // path motions: the parent's path (copied within the pattern), then the body's own
    let total: usize = {
        let mut len = vec![0usize; m.bodies.len()];
        for b in 0..m.bodies.len() {
            len[b] = m.bodies[b].parent.map_or(0, |p| len[p]) + m.bodies[b].motions.len();
        }
        len.iter().sum()
    };
    m.path_motions.idx.reserve_exact(total);
    for b in 0..m.bodies.len() {
        let start = m.path_motions.idx.len();
        if let Some(par) = m.bodies[b].parent {
            let r = m.path_motions.ranges[par].clone();
            m.path_motions.idx.extend_from_within(r);
        }
        m.path_motions.idx.extend(m.bodies[b].motions.clone());
        m.path_motions.ranges.push(start..m.path_motions.idx.len());
    }
    // coordinate dependencies (on independent coordinates)
    for c in &m.coordinates {
        match (&c.dependency, c.independent_index) {
            (_, Some(k)) => m.coord_deps.push([k]),
            (Some((_, args)), None) => {
                let s: BTreeSet<usize> = args.iter().map(|&a| m.coordinates[a].independent_index.unwrap()).collect();
                m.coord_deps.push(s);
            }
            (None, None) => unreachable!(),
        }
    }
    for mo in &m.motions {
        let s: BTreeSet<usize> = match &mo.drive {
            Drive::Coordinate(c) => m.coord_deps.get(*c).iter().copied().collect(),
            Drive::Function { args, .. } => args.iter().flat_map(|&a| m.coord_deps.get(a).iter().copied()).collect(),
        };
        m.motion_deps.push(s);
    }
    let body_cols = |m: &Model, b: usize, skip: usize| -> BTreeSet<usize> {
        m.path_motions.get(b)[skip..].iter().flat_map(|&mo| m.motion_deps.get(mo).iter().copied()).collect()
    };
    for i in 0..m.markers.len() {
        let s = body_cols(m, m.markers[i].body, 0);
        m.marker_columns.push(s);
    }
    for l in 0..m.loops.len() {
        let lc = &m.loops[l];
        let skip = m.path_motions.get(lc.ancestor).len();
        let mut s = body_cols(m, lc.shadow, skip);
        s.extend(body_cols(m, lc.node_body, skip));
        m.loop_columns.push(s);
    }
}
