//! Workloads shared by the benches.

/// A torus of `rings x segments` quads (2 triangles each), as OBJ text with normals.
pub fn torus_obj(rings: usize, segments: usize) -> String {
    let (big, small) = (1.0f64, 0.35f64);
    let mut text = String::from("# generated torus\n");
    for i in 0..rings {
        let u = i as f64 / rings as f64 * std::f64::consts::TAU;
        for j in 0..segments {
            let v = j as f64 / segments as f64 * std::f64::consts::TAU;
            let (x, y, z) = (
                (big + small * v.cos()) * u.cos(),
                small * v.sin(),
                (big + small * v.cos()) * u.sin(),
            );
            text.push_str(&format!("v {x:.6} {y:.6} {z:.6}\n"));
            text.push_str(&format!(
                "vn {:.6} {:.6} {:.6}\n",
                v.cos() * u.cos(),
                v.sin(),
                v.cos() * u.sin()
            ));
        }
    }
    let at = |i: usize, j: usize| (i % rings) * segments + (j % segments) + 1;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            text.push_str(&format!(
                "f {a}//{a} {d}//{d} {c}//{c}\nf {a}//{a} {c}//{c} {b}//{b}\n"
            ));
        }
    }
    text
}
