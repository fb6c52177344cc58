//! Proof that specialisation removes the work a scene does not use. For a scene, the constants come
//! from the renderer's own derivation (`Specialization::for_scene`); `spirv-opt` (Debian spirv-tools,
//! installed by scripts/setup.sh; the test fails without it) sets them as the defaults, freezes them
//! into constants and optimises, which is what a driver does with VkSpecializationInfo. The optimised
//! module is then parsed here and its loops, `pow` calls, divisions and reads of each light and
//! material member are counted. Every check is paired with the generic pipeline's module, which must
//! still contain what the specialised one lacks, so a check that could not see the difference fails.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;
use std::process::Command;

use illum::gpu::shader::{LIT_FP16_FRAG, LIT_FRAG, LIT_VERT};
use illum::render::specialization::{LightFeatures, Specialization};
use illum::scene::Scene;

// SPIR-V opcodes, decorations and GLSL.std.450 instructions used below (SPIR-V 1.6 unified spec).
const OP_NAME: u16 = 5;
const OP_MEMBER_NAME: u16 = 6;
const OP_EXT_INST_IMPORT: u16 = 11;
const OP_EXT_INST: u16 = 12;
const OP_CONSTANT: u16 = 43;
const OP_SPEC_CONSTANT_TRUE: u16 = 48;
const OP_SPEC_CONSTANT_FALSE: u16 = 49;
const OP_SPEC_CONSTANT: u16 = 50;
const OP_LOAD: u16 = 61;
const OP_COPY_OBJECT: u16 = 83;
const OP_COMPOSITE_EXTRACT: u16 = 81;
const OP_COPY_LOGICAL: u16 = 400;
const OP_ACCESS_CHAIN: u16 = 65;
const OP_IN_BOUNDS_ACCESS_CHAIN: u16 = 66;
const OP_DECORATE: u16 = 71;
const OP_FDIV: u16 = 136;
const OP_LOOP_MERGE: u16 = 246;
const DECORATION_SPEC_ID: u32 = 1;
const DECORATION_BINDING: u32 = 33;
const GLSL_POW: u32 = 26;

/// Bindings of blocks.glsl.
const LIGHT_BINDING: u32 = 1;
const MATERIAL_BINDING: u32 = 2;

struct Module {
    instructions: Vec<(u16, Vec<u32>)>,
}

/// A literal string operand: UTF-8, NUL-terminated, packed into words.
fn literal_string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

impl Module {
    fn parse(bytes: &[u8]) -> Module {
        let words: Vec<u32> = bytes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        assert_eq!(words.first(), Some(&0x0723_0203), "SPIR-V magic number");
        let mut instructions = Vec::new();
        let mut at = 5; // after the header
        while at < words.len() {
            let count = (words[at] >> 16) as usize;
            assert!(count > 0 && at + count <= words.len(), "malformed SPIR-V");
            instructions.push((words[at] as u16, words[at + 1..at + count].to_vec()));
            at += count;
        }
        Module { instructions }
    }

    fn ops(&self, opcode: u16) -> impl Iterator<Item = &[u32]> {
        self.instructions
            .iter()
            .filter(move |(op, _)| *op == opcode)
            .map(|(_, operands)| operands.as_slice())
    }

    fn count(&self, opcode: u16) -> usize {
        self.ops(opcode).count()
    }

    /// `OpExtInst ... GLSL.std.450 Pow` calls.
    fn pow_count(&self) -> usize {
        let glsl = self
            .ops(OP_EXT_INST_IMPORT)
            .find(|o| literal_string(&o[1..]) == "GLSL.std.450")
            .map(|o| o[0]);
        self.ops(OP_EXT_INST)
            .filter(|o| Some(o[2]) == glsl && o[3] == GLSL_POW)
            .count()
    }

    /// Spec constant ids, and whether each is a bool.
    fn spec_ids(&self) -> HashMap<u32, bool> {
        let targets: HashMap<u32, u32> = self
            .ops(OP_DECORATE)
            .filter(|o| o[1] == DECORATION_SPEC_ID)
            .map(|o| (o[0], o[2]))
            .collect();
        let mut ids = HashMap::new();
        for (op, operands) in &self.instructions {
            let is_bool = match *op {
                OP_SPEC_CONSTANT_TRUE | OP_SPEC_CONSTANT_FALSE => true,
                OP_SPEC_CONSTANT => false,
                _ => continue,
            };
            if let Some(&spec_id) = targets.get(&operands[1]) {
                ids.insert(spec_id, is_bool);
            }
        }
        ids
    }

    /// Names of the members of the struct type called `name`, by index.
    fn member_names(&self, name: &str) -> Vec<String> {
        let id = self
            .ops(OP_NAME)
            .find(|o| literal_string(&o[1..]) == name)
            .map(|o| o[0])
            .unwrap_or_else(|| panic!("no type named {name}"));
        let mut members: Vec<(u32, String)> = self
            .ops(OP_MEMBER_NAME)
            .filter(|o| o[0] == id)
            .map(|o| (o[1], literal_string(&o[2..])))
            .collect();
        members.sort();
        members.into_iter().map(|(_, n)| n).collect()
    }

    /// Names of the members of `element` read through the descriptor at `binding`, whose block
    /// wraps one array of `element`s: access chains (indices: array member, element, member), and
    /// loads of a whole element (and its copies) followed by `OpCompositeExtract`s of members. A whole
    /// element used
    /// any other way counts as reading every member.
    fn members_read(&self, binding: u32, element: &str) -> BTreeSet<String> {
        let Some(variable) = self
            .ops(OP_DECORATE)
            .find(|o| o[1] == DECORATION_BINDING && o[2] == binding)
            .map(|o| o[0])
        else {
            return BTreeSet::new(); // the optimiser removed the block: nothing is read
        };
        let names = self.member_names(element);
        let constants: HashMap<u32, u32> = self.ops(OP_CONSTANT).map(|o| (o[1], o[2])).collect();
        // Pointer id -> the indices from the block variable to it (None: not a constant).
        let mut chains: HashMap<u32, Vec<Option<u32>>> = HashMap::from([(variable, Vec::new())]);
        // Ids of whole elements loaded by value.
        let mut elements = BTreeSet::new();
        let mut read = BTreeSet::new();
        for (op, o) in &self.instructions {
            match *op {
                OP_ACCESS_CHAIN | OP_IN_BOUNDS_ACCESS_CHAIN if chains.contains_key(&o[2]) => {
                    let mut path = chains[&o[2]].clone();
                    path.extend(o[3..].iter().map(|i| constants.get(i).copied()));
                    if let Some(member) = path.get(2) {
                        let member = member.expect("member indices are constants") as usize;
                        read.insert(names[member].clone());
                    }
                    chains.insert(o[1], path);
                }
                OP_LOAD if chains.get(&o[2]).is_some_and(|path| path.len() == 2) => {
                    elements.insert(o[1]);
                }
                // The block's explicitly laid out struct, copied to the function's own layout.
                OP_COPY_LOGICAL | OP_COPY_OBJECT if elements.contains(&o[2]) => {
                    elements.insert(o[1]);
                }
                OP_COMPOSITE_EXTRACT if elements.contains(&o[2]) => {
                    read.insert(names[o[3] as usize].clone());
                }
                OP_NAME | OP_MEMBER_NAME | OP_DECORATE => {}
                _ => {
                    if o.iter().any(|id| elements.contains(id)) {
                        read.extend(names.iter().cloned());
                    }
                }
            }
        }
        read
    }
}

/// Runs `spirv-opt` with `constants` frozen in and returns the optimised module.
fn specialise(spirv: &[u8], constants: &[(u32, u32)]) -> Module {
    let ids = Module::parse(spirv).spec_ids();
    let values: Vec<String> = constants
        .iter()
        .filter_map(|&(id, value)| {
            // A stage declares only the constants its code uses; booleans are written as words.
            let is_bool = *ids.get(&id)?;
            Some(match (is_bool, value) {
                (true, 0) => format!("{id}:false"),
                (true, _) => format!("{id}:true"),
                (false, v) => format!("{id}:{v}"),
            })
        })
        .collect();
    let dir = tempfile::tempdir().expect("temp dir");
    let input = dir.path().join("in.spv");
    let output = dir.path().join("out.spv");
    std::fs::write(&input, spirv).expect("write SPIR-V");
    let result = Command::new("spirv-opt")
        .arg("--set-spec-const-default-value")
        .arg(values.join(" "))
        .args([
            "--freeze-spec-const",
            "--fold-spec-const-op-composite",
            "-O",
        ])
        .arg(&input)
        .arg("-o")
        .arg(&output)
        .output()
        .unwrap_or_else(|e| {
            panic!("spirv-opt is required (Debian spirv-tools; run scripts/setup.sh): {e}")
        });
    assert!(
        result.status.success(),
        "spirv-opt failed: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    let module = Module::parse(&std::fs::read(&output).expect("read optimised SPIR-V"));
    assert!(
        module.spec_ids().is_empty(),
        "every specialisation constant was frozen"
    );
    module
}

fn scene(toml: &str) -> Scene {
    Scene::from_str(toml, Path::new("specialization.toml")).expect("valid scene")
}

/// The fragment stage's module for `scene`, specialised or generic.
fn fragment(spirv: &[u8], scene: &Scene, generic: bool) -> Module {
    let mut spec = Specialization::for_scene(scene, false, false);
    if generic {
        spec.lights = LightFeatures::GENERIC;
    }
    specialise(spirv, &spec.constants())
}

fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// glmark2's workload: one directional light, a specular material, no emission, Blinn-Phong.
const ONE_DIRECTIONAL: &str = r#"
[shading]
model = "blinn-phong"
[materials.shiny]
diffuse = [0, 0, 1]
specular = [1, 1, 1]
shininess = 100
[[objects]]
mesh = "sphere"
material = "shiny"
[[lights]]
type = "directional"
direction = [-1, -1, -1]
"#;

fn assert_one_directional_is_straight_line(stage: &str, spirv: &[u8]) {
    let s = scene(ONE_DIRECTIONAL);
    let specialised = fragment(spirv, &s, false);
    let generic = fragment(spirv, &s, true);

    // The generic module keeps one loop per light type; the specialised one has no loop at all.
    assert!(generic.count(OP_LOOP_MERGE) >= 3, "{stage}: generic loops");
    assert_eq!(
        specialised.count(OP_LOOP_MERGE),
        0,
        "{stage}: specialised loops"
    );
    // One pow: the specular exponent. The generic module also has the spot exponent's.
    assert_eq!(specialised.pow_count(), 1, "{stage}: specialised pow");
    assert!(generic.pow_count() >= 2, "{stage}: generic pow");
    // No division: neither the attenuation 1/(k_c + k_l d + k_q d^2) nor L = v / d.
    assert_eq!(
        specialised.count(OP_FDIV),
        0,
        "{stage}: specialised divisions"
    );
    assert!(generic.count(OP_FDIV) >= 2, "{stage}: generic divisions");
    // Only what a directional light needs is read from the light buffer.
    assert_eq!(
        specialised.members_read(LIGHT_BINDING, "Light"),
        set(&["color", "direction"]),
        "{stage}: specialised light reads"
    );
    let all = set(&[
        "attenuation",
        "color",
        "direction",
        "position",
        "range",
        "spot_cos_cutoff",
        "spot_cos_inner",
        "spot_exponent",
    ]);
    assert_eq!(
        generic.members_read(LIGHT_BINDING, "Light"),
        all,
        "{stage}: generic light reads"
    );
    // No emission.
    assert!(!specialised
        .members_read(MATERIAL_BINDING, "Material")
        .contains("emission"));
    assert!(generic
        .members_read(MATERIAL_BINDING, "Material")
        .contains("emission"));
}

#[test]
fn one_directional_light_runs_straight_line_code() {
    assert_one_directional_is_straight_line("lit.frag", LIT_FRAG);
}

#[test]
fn one_directional_light_runs_straight_line_code_in_fp16() {
    assert_one_directional_is_straight_line("lit_fp16.frag", LIT_FP16_FRAG);
}

#[test]
fn gouraud_vertex_stage_is_specialised_too() {
    let s = scene(ONE_DIRECTIONAL);
    let gouraud = Specialization::for_scene(&s, true, true);
    let mut generic = gouraud;
    generic.lights = LightFeatures::GENERIC;
    let specialised = specialise(LIT_VERT, &gouraud.constants());
    let generic = specialise(LIT_VERT, &generic.constants());
    assert_eq!(specialised.count(OP_LOOP_MERGE), 0);
    assert!(generic.count(OP_LOOP_MERGE) >= 3);
    assert_eq!(
        specialised.members_read(LIGHT_BINDING, "Light"),
        set(&["color", "direction"])
    );
    // Per fragment, the vertex stage lights nothing at all.
    let per_fragment = Specialization::for_scene(&s, false, false);
    let per_fragment = specialise(LIT_VERT, &per_fragment.constants());
    assert!(per_fragment.members_read(LIGHT_BINDING, "Light").is_empty());
    assert_eq!(per_fragment.pow_count(), 0);
}

#[test]
fn lambert_and_zero_specular_drop_the_specular_pow() {
    let lambert = scene(&ONE_DIRECTIONAL.replace("blinn-phong", "lambert"));
    assert_eq!(fragment(LIT_FRAG, &lambert, false).pow_count(), 0);
    let matte = scene(&ONE_DIRECTIONAL.replace("specular = [1, 1, 1]", "specular = [0, 0, 0]"));
    let specialised = fragment(LIT_FRAG, &matte, false);
    assert_eq!(specialised.pow_count(), 0);
    assert!(!specialised
        .members_read(MATERIAL_BINDING, "Material")
        .contains("specular"));
    assert!(fragment(LIT_FRAG, &matte, true).pow_count() >= 2);
}

#[test]
fn unattenuated_point_lights_have_no_attenuation_or_cone() {
    let points = r#"
[[objects]]
mesh = "sphere"
[[lights]]
type = "point"
position = [0, 0, 5]
[[lights]]
type = "spot"
position = [0, 5, 0]
"#;
    let s = scene(points);
    let specialised = fragment(LIT_FRAG, &s, false);
    // Two point lights (the cone-less spot is one): one loop, L = v / d its only division.
    assert_eq!(specialised.count(OP_LOOP_MERGE), 1);
    assert_eq!(specialised.count(OP_FDIV), 1);
    assert_eq!(
        specialised.members_read(LIGHT_BINDING, "Light"),
        set(&["color", "position"])
    );
    // With attenuation, its division and read come back.
    let attenuated = scene(&points.replace(
        "position = [0, 0, 5]",
        "position = [0, 0, 5]\nattenuation = [1, 0.1, 0]",
    ));
    let attenuated = fragment(LIT_FRAG, &attenuated, false);
    assert_eq!(attenuated.count(OP_FDIV), 2);
    assert_eq!(
        attenuated.members_read(LIGHT_BINDING, "Light"),
        set(&["attenuation", "color", "position"])
    );
}

#[test]
fn spot_exponents_are_compiled_in_only_when_used() {
    let spot = r#"
[[objects]]
mesh = "sphere"
[[lights]]
type = "spot"
position = [0, 0, 5]
cutoff = 30
"#;
    let s = scene(spot);
    let specialised = fragment(LIT_FRAG, &s, false);
    assert_eq!(specialised.count(OP_LOOP_MERGE), 0);
    assert_eq!(specialised.pow_count(), 0, "no specular, no exponent");
    assert_eq!(
        specialised.members_read(LIGHT_BINDING, "Light"),
        set(&["color", "direction", "position", "spot_cos_cutoff"])
    );
    let with_exponent = scene(&spot.replace("cutoff = 30", "cutoff = 30\nexponent = 8"));
    let with_exponent = fragment(LIT_FRAG, &with_exponent, false);
    assert_eq!(with_exponent.pow_count(), 1);
    assert!(with_exponent
        .members_read(LIGHT_BINDING, "Light")
        .contains("spot_exponent"));
}

#[test]
fn ranges_and_smooth_cones_are_compiled_in_only_when_used() {
    let spot = r#"
[[objects]]
mesh = "sphere"
[[lights]]
type = "spot"
position = [0, 0, 5]
cutoff = 30
"#;
    let hard = fragment(LIT_FRAG, &scene(spot), false);
    let hard_reads = hard.members_read(LIGHT_BINDING, "Light");
    assert!(!hard_reads.contains("range") && !hard_reads.contains("spot_cos_inner"));
    // L = v / d is the hard spot's only division.
    assert_eq!(hard.count(OP_FDIV), 1);

    // A range brings back its read and its division d / R.
    let ranged = fragment(
        LIT_FRAG,
        &scene(&spot.replace("cutoff = 30", "cutoff = 30\nrange = 8")),
        false,
    );
    let ranged_reads = ranged.members_read(LIGHT_BINDING, "Light");
    assert!(ranged_reads.contains("range") && !ranged_reads.contains("spot_cos_inner"));
    assert_eq!(ranged.count(OP_FDIV), 2);

    // A smooth cone brings back the inner cosine and its division by the cone's width.
    let smooth = fragment(
        LIT_FRAG,
        &scene(&spot.replace("cutoff = 30", "cutoff = 30\ninner_cutoff = 20")),
        false,
    );
    let smooth_reads = smooth.members_read(LIGHT_BINDING, "Light");
    assert!(smooth_reads.contains("spot_cos_inner") && !smooth_reads.contains("range"));
    assert_eq!(smooth.count(OP_FDIV), 2);

    // The generic module has both.
    let generic = fragment(LIT_FRAG, &scene(spot), true);
    let generic_reads = generic.members_read(LIGHT_BINDING, "Light");
    assert!(generic_reads.contains("range") && generic_reads.contains("spot_cos_inner"));
}
