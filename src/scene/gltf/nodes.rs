//! The node hierarchy: which scene is drawn (the default scene, else scene 0, else every root
//! node), the checks that make it a forest (no node with two parents, no cycle, scene nodes are
//! roots), and every node's world transform, composed in f64 from its TRS or matrix. The walk is
//! iterative, so a deep hierarchy cannot overflow the stack, and a cycle is found by following
//! parent links (each node is visited a bounded number of times), never by recursing into it.

use glam::{DMat4, DQuat, DVec3};
use gltf::json::Root;

use super::Fail;

/// A node reached from the drawn scene, with its world transform.
#[derive(Debug, Clone, Copy)]
pub(super) struct Placed {
    pub node: usize,
    pub world: DMat4,
}

/// Which scene the walk started from, for messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum Drawn {
    /// `scene`, the default scene.
    Default(usize),
    /// `scenes[0]`, for a file without a default scene.
    First,
    /// No scene at all: every node without a parent.
    Roots,
}

/// The parent of every node, refusing a node listed as a child twice.
fn parents(root: &Root) -> Result<Vec<Option<usize>>, Fail> {
    let count = root.nodes.len();
    let mut parent: Vec<Option<usize>> = vec![None; count];
    for (p, node) in root.nodes.iter().enumerate() {
        for (k, child) in node.children.iter().flatten().enumerate() {
            let c = child.value();
            let at = format!("nodes[{p}].children[{k}]");
            let slot = parent
                .get_mut(c)
                .ok_or_else(|| Fail::at(&at, format!("nodes[{c}] does not exist")))?;
            if let Some(other) = *slot {
                return Err(Fail::at(
                    at,
                    format!(
                        "nodes[{c}] already has a parent, nodes[{other}]: the node hierarchy must \
                         be a forest (each node has at most one parent)"
                    ),
                ));
            }
            *slot = Some(p);
        }
    }
    Ok(parent)
}

/// Refuses a cycle of parent links: from every node, the walk up to a root visits each node once
/// per start at most, and a node already finished ends it early, so this is linear overall.
fn check_acyclic(parent: &[Option<usize>]) -> Result<(), Fail> {
    const UNSEEN: usize = usize::MAX;
    let mut seen_from = vec![UNSEEN; parent.len()];
    let mut done = vec![false; parent.len()];
    for start in 0..parent.len() {
        let mut chain = Vec::new();
        let mut at = Some(start);
        while let Some(n) = at {
            if done[n] {
                break;
            }
            if seen_from[n] == start {
                return Err(cycle_error(&chain, n));
            }
            seen_from[n] = start;
            chain.push(n);
            at = parent[n];
        }
        for n in chain {
            done[n] = true;
        }
    }
    Ok(())
}

/// Nodes of a cycle shown in its message; the rest are counted.
const CYCLE_SHOWN: usize = 6;

/// The cycle through `n` that `chain` (a walk up parent links) closed: its first nodes and its
/// length, so a cycle of 100,000 nodes is a short message.
fn cycle_error(chain: &[usize], n: usize) -> Fail {
    let cycle: Vec<usize> = chain.iter().copied().skip_while(|&m| m != n).collect();
    let mut shown: Vec<String> = cycle
        .iter()
        .take(CYCLE_SHOWN)
        .map(|m| format!("nodes[{m}]"))
        .collect();
    if cycle.len() > CYCLE_SHOWN {
        shown.push(format!("… {} more", cycle.len() - CYCLE_SHOWN));
    }
    shown.push(format!("nodes[{n}]"));
    Fail::at(
        format!("nodes[{n}]"),
        format!(
            "the node hierarchy has a cycle of {} node(s) ({}, each the parent of the one before)",
            cycle.len(),
            shown.join(" -> ")
        ),
    )
}

/// A node's local transform: its matrix, or T * R * S, in f64.
fn local(root: &Root, n: usize) -> Result<DMat4, Fail> {
    let node = &root.nodes[n];
    let at = format!("nodes[{n}]");
    let m = match node.matrix {
        Some(matrix) => DMat4::from_cols_array(&matrix.map(f64::from)),
        None => {
            let t = DVec3::from_array(node.translation.unwrap_or([0.0; 3]).map(f64::from));
            let s = DVec3::from_array(node.scale.unwrap_or([1.0; 3]).map(f64::from));
            let [x, y, z, w] = node
                .rotation
                .map_or([0.0, 0.0, 0.0, 1.0], |q| q.0)
                .map(f64::from);
            let q = DQuat::from_xyzw(x, y, z, w);
            let length = q.length();
            if !(length > 0.0 && length.is_finite()) {
                return Err(Fail::at(
                    format!("{at}.rotation"),
                    format!("[{x}, {y}, {z}, {w}] is not a rotation (a unit quaternion)"),
                ));
            }
            DMat4::from_scale_rotation_translation(s, q / length, t)
        }
    };
    if !m.is_finite() {
        return Err(Fail::at(at, "the transform is not finite"));
    }
    Ok(m)
}

/// The nodes of the drawn scene in depth-first order (a parent before its children, children in
/// the order listed), each with its world transform.
pub(super) fn walk(root: &Root) -> Result<(Drawn, Vec<Placed>), Fail> {
    let parent = parents(root)?;
    check_acyclic(&parent)?;
    let (drawn, roots, at): (Drawn, Vec<usize>, String) = match (root.scene, root.scenes.first()) {
        (Some(s), _) => {
            let scene = root.scenes.get(s.value()).ok_or_else(|| {
                Fail::at("scene", format!("scenes[{}] does not exist", s.value()))
            })?;
            let nodes = scene.nodes.iter().map(|n| n.value()).collect();
            (
                Drawn::Default(s.value()),
                nodes,
                format!("scenes[{}]", s.value()),
            )
        }
        (None, Some(scene)) => {
            let nodes = scene.nodes.iter().map(|n| n.value()).collect();
            (Drawn::First, nodes, "scenes[0]".to_string())
        }
        (None, None) => {
            let nodes = (0..root.nodes.len())
                .filter(|&n| parent[n].is_none())
                .collect();
            (Drawn::Roots, nodes, "nodes".to_string())
        }
    };
    let mut visited = vec![false; root.nodes.len()];
    let mut out = Vec::new();
    let mut stack: Vec<(usize, DMat4)> = Vec::new();
    for (k, &n) in roots.iter().enumerate().rev() {
        let key = format!("{at}.nodes[{k}]");
        if n >= root.nodes.len() {
            return Err(Fail::at(key, format!("nodes[{n}] does not exist")));
        }
        if let Some(p) = parent[n] {
            return Err(Fail::at(
                key,
                format!("nodes[{n}] is a child of nodes[{p}]: a scene lists root nodes only"),
            ));
        }
        stack.push((n, DMat4::IDENTITY));
    }
    while let Some((n, parent_world)) = stack.pop() {
        if std::mem::replace(&mut visited[n], true) {
            return Err(Fail::at(
                format!("{at}.nodes"),
                format!("nodes[{n}] is listed twice"),
            ));
        }
        let world = parent_world * local(root, n)?;
        if !world.is_finite() {
            return Err(Fail::at(
                format!("nodes[{n}]"),
                "the world transform (the product of its ancestors' transforms) is not finite",
            ));
        }
        out.push(Placed { node: n, world });
        for child in root.nodes[n].children.iter().flatten().rev() {
            stack.push((child.value(), world));
        }
    }
    Ok((drawn, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(links: &[(usize, usize)], count: usize) -> Vec<Option<usize>> {
        let mut parent = vec![None; count];
        for &(child, p) in links {
            parent[child] = Some(p);
        }
        parent
    }

    #[test]
    fn cycles_are_found_without_recursion() {
        assert!(check_acyclic(&chain(&[(1, 0), (2, 1)], 3)).is_ok());
        let fail = check_acyclic(&chain(&[(0, 1), (1, 0), (3, 0)], 4)).unwrap_err();
        assert!(fail.message.contains("cycle"), "{}", fail.message);
        assert!(check_acyclic(&chain(&[(0, 0)], 1)).is_err());
        // A chain of a million nodes: no stack to overflow, linear time.
        let deep: Vec<Option<usize>> = (0..1_000_000usize).map(|i| i.checked_sub(1)).collect();
        assert!(check_acyclic(&deep).is_ok());
    }

    #[test]
    fn a_long_cycle_is_a_short_message() {
        let n = 100_000;
        let ring: Vec<Option<usize>> = (0..n).map(|i| Some((i + 1) % n)).collect();
        let fail = check_acyclic(&ring).unwrap_err();
        assert!(fail.message.len() < 200, "{}", fail.message);
        assert_eq!(
            fail.message,
            "the node hierarchy has a cycle of 100000 node(s) (nodes[0] -> nodes[1] -> nodes[2] \
             -> nodes[3] -> nodes[4] -> nodes[5] -> … 99994 more -> nodes[0], each the parent of \
             the one before)"
        );
        let two = check_acyclic(&chain(&[(0, 1), (1, 0)], 2)).unwrap_err();
        assert!(two
            .message
            .contains("a cycle of 2 node(s) (nodes[0] -> nodes[1] -> nodes[0]"));
    }
}
