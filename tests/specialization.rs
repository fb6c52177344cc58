//! Proof that specialisation removes the work a scene does not use. For a scene, the constants come
//! from the renderer's own derivation (`Specialization::for_scene`); `spirv-opt` (Debian spirv-tools,
//! installed by scripts/setup.sh; the test fails without it) sets them as the defaults, freezes them
//! into constants and optimises, which is what a driver does with VkSpecializationInfo. The optimised
//! module is then parsed here and its loops, `pow` calls, divisions and reads of each light and
//! material member are counted. Every check is paired with the generic pipeline's module, which must
//! still contain what the specialised one lacks, so a check that could not see the difference fails.
//!
//! The equation's code is checked in the fragment stage that reads the lights from LightBuffer
//! (the interface of many lights and of the generic pipeline); with the lights as flat inputs the
//! same code reads them from lit.vert's copies, and the last tests check that such a fragment stage
//! reads no block at all, per fragment, and what its vertex stage copies.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;
use std::process::Command;

use illum::gpu::shader::LitInterface;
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
const OP_VARIABLE: u16 = 59;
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
/// Storage classes of a block: uniform, push constant, storage buffer.
const BLOCK_STORAGE_CLASSES: [u32; 3] = [2, 9, 12];

/// The lit modules the checks read: the fragment stage with the lights read from LightBuffer and the
/// material from lit.vert's flat copy, the same with the material read per fragment (the bench's
/// walk back; the checks of material reads need it), and Gouraud's vertex stage.
fn buffer_lights(position: bool) -> LitInterface {
    LitInterface::Fragment {
        position,
        flat_lights: 0,
    }
}
fn lit_frag() -> &'static [u8] {
    buffer_lights(true).fragment().expect("built")
}
fn lit_fp16_frag() -> &'static [u8] {
    buffer_lights(true).fragment_fp16().expect("built")
}
fn material_per_fragment_frag() -> &'static [u8] {
    LitInterface::MaterialPerFragment { position: true }
        .fragment()
        .expect("built")
}
fn gouraud_vert() -> &'static [u8] {
    LitInterface::Gouraud.vertex().expect("built")
}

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

impl Module {
    /// Block variables (uniform, push-constant and storage blocks) the module still declares after
    /// optimisation, which removes the unused ones.
    fn block_variables(&self) -> usize {
        self.ops(OP_VARIABLE)
            .filter(|o| BLOCK_STORAGE_CLASSES.contains(&o[2]))
            .count()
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
    // The material: no emission, read per fragment or copied by the vertex stage.
    let material = fragment(material_per_fragment_frag(), &s, false);
    assert!(!material
        .members_read(MATERIAL_BINDING, "Material")
        .contains("emission"));
    assert!(fragment(material_per_fragment_frag(), &s, true)
        .members_read(MATERIAL_BINDING, "Material")
        .contains("emission"));
}

#[test]
fn one_directional_light_runs_straight_line_code() {
    assert_one_directional_is_straight_line("lit.frag", lit_frag());
}

#[test]
fn one_directional_light_runs_straight_line_code_in_fp16() {
    assert_one_directional_is_straight_line("lit_fp16.frag", lit_fp16_frag());
}

#[test]
fn gouraud_vertex_stage_is_specialised_too() {
    let s = scene(ONE_DIRECTIONAL);
    let gouraud = Specialization::for_scene(&s, true, true);
    let mut generic = gouraud;
    generic.lights = LightFeatures::GENERIC;
    let specialised = specialise(gouraud_vert(), &gouraud.constants());
    let generic = specialise(gouraud_vert(), &generic.constants());
    assert_eq!(specialised.count(OP_LOOP_MERGE), 0);
    assert!(generic.count(OP_LOOP_MERGE) >= 3);
    assert_eq!(
        specialised.members_read(LIGHT_BINDING, "Light"),
        set(&["color", "direction"])
    );
    // Per fragment, the vertex stage lights nothing at all: with the lights read per fragment it
    // does not read them; with the lights flat it copies them, but evaluates no power.
    let per_fragment = Specialization::for_scene(&s, false, false);
    let buffer = specialise(
        buffer_lights(true).vertex().expect("built"),
        &per_fragment.constants(),
    );
    assert!(buffer.members_read(LIGHT_BINDING, "Light").is_empty());
    assert_eq!(buffer.pow_count(), 0);
    let flat = per_fragment.interface(128).vertex().expect("built");
    assert_eq!(specialise(flat, &per_fragment.constants()).pow_count(), 0);
}

#[test]
fn lambert_and_zero_specular_drop_the_specular_pow() {
    let lambert = scene(&ONE_DIRECTIONAL.replace("blinn-phong", "lambert"));
    assert_eq!(fragment(lit_frag(), &lambert, false).pow_count(), 0);
    let matte = scene(&ONE_DIRECTIONAL.replace("specular = [1, 1, 1]", "specular = [0, 0, 0]"));
    let specialised = fragment(lit_frag(), &matte, false);
    assert_eq!(specialised.pow_count(), 0);
    assert!(!fragment(material_per_fragment_frag(), &matte, false)
        .members_read(MATERIAL_BINDING, "Material")
        .contains("specular"));
    assert!(fragment(material_per_fragment_frag(), &matte, true)
        .members_read(MATERIAL_BINDING, "Material")
        .contains("specular"));
    assert!(fragment(lit_frag(), &matte, true).pow_count() >= 2);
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
    let specialised = fragment(lit_frag(), &s, false);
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
    let attenuated = fragment(lit_frag(), &attenuated, false);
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
    let specialised = fragment(lit_frag(), &s, false);
    assert_eq!(specialised.count(OP_LOOP_MERGE), 0);
    assert_eq!(specialised.pow_count(), 0, "no specular, no exponent");
    assert_eq!(
        specialised.members_read(LIGHT_BINDING, "Light"),
        set(&["color", "direction", "position", "spot_cos_cutoff"])
    );
    let with_exponent = scene(&spot.replace("cutoff = 30", "cutoff = 30\nexponent = 8"));
    let with_exponent = fragment(lit_frag(), &with_exponent, false);
    assert_eq!(with_exponent.pow_count(), 1);
    assert!(with_exponent
        .members_read(LIGHT_BINDING, "Light")
        .contains("spot_exponent"));
}

/// The fragment stage of the interface the renderer picks for `toml` on a 128-component device
/// (lavapipe's), specialised, and its vertex stage.
fn own_stages(toml: &str) -> (LitInterface, Module, Module) {
    let s = scene(toml);
    let spec = Specialization::for_scene(&s, false, false);
    let interface = spec.interface(128);
    let vertex = specialise(interface.vertex().expect("built"), &spec.constants());
    let fragment = specialise(interface.fragment().expect("built"), &spec.constants());
    (interface, vertex, fragment)
}

#[test]
fn with_flat_inputs_no_block_is_read_per_fragment() {
    // glmark2's cat scene: one directional light, an infinite viewer.
    let cat = ONE_DIRECTIONAL.replace("[shading]", "[shading]\nlocal_viewer = false");
    let showcase = r#"
[materials.m]
emission = [0.1, 0, 0]
[[objects]]
mesh = "sphere"
material = "m"
[[lights]]
type = "directional"
[[lights]]
type = "point"
position = [0, 0, 5]
attenuation = [1, 0.1, 0.01]
[[lights]]
type = "spot"
position = [0, 5, 0]
cutoff = 30
exponent = 4
"#;
    for toml in [cat.as_str(), ONE_DIRECTIONAL, showcase] {
        let (interface, vertex, fragment) = own_stages(toml);
        assert!(
            matches!(interface, LitInterface::Fragment { flat_lights, .. } if flat_lights > 0),
            "{interface:?}"
        );
        // Per fragment: no uniform, push-constant or storage block at all (each would be a
        // per-lane gather on lavapipe), where the buffer-reading build still has them.
        assert_eq!(fragment.block_variables(), 0, "{interface:?}");
        let spec = Specialization::for_scene(&scene(toml), false, false);
        assert!(specialise(lit_frag(), &spec.constants()).block_variables() > 0);
        // The vertex stage copies the material and the lights instead.
        assert!(!vertex.members_read(MATERIAL_BINDING, "Material").is_empty());
        assert!(vertex
            .members_read(LIGHT_BINDING, "Light")
            .contains("color"));
    }
    // The cat needs no interpolated point; a local viewer does.
    assert!(matches!(
        own_stages(&cat).0,
        LitInterface::Fragment {
            position: false,
            ..
        }
    ));
    assert!(matches!(
        own_stages(ONE_DIRECTIONAL).0,
        LitInterface::Fragment { position: true, .. }
    ));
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
    let hard = fragment(lit_frag(), &scene(spot), false);
    let hard_reads = hard.members_read(LIGHT_BINDING, "Light");
    assert!(!hard_reads.contains("range") && !hard_reads.contains("spot_cos_inner"));
    // L = v / d is the hard spot's only division.
    assert_eq!(hard.count(OP_FDIV), 1);

    // A range brings back its read and its division d / R.
    let ranged = fragment(
        lit_frag(),
        &scene(&spot.replace("cutoff = 30", "cutoff = 30\nrange = 8")),
        false,
    );
    let ranged_reads = ranged.members_read(LIGHT_BINDING, "Light");
    assert!(ranged_reads.contains("range") && !ranged_reads.contains("spot_cos_inner"));
    assert_eq!(ranged.count(OP_FDIV), 2);

    // A smooth cone brings back the inner cosine and its division by the cone's width.
    let smooth = fragment(
        lit_frag(),
        &scene(&spot.replace("cutoff = 30", "cutoff = 30\ninner_cutoff = 20")),
        false,
    );
    let smooth_reads = smooth.members_read(LIGHT_BINDING, "Light");
    assert!(smooth_reads.contains("spot_cos_inner") && !smooth_reads.contains("range"));
    assert_eq!(smooth.count(OP_FDIV), 2);

    // The generic module has both.
    let generic = fragment(lit_frag(), &scene(spot), true);
    let generic_reads = generic.members_read(LIGHT_BINDING, "Light");
    assert!(generic_reads.contains("range") && generic_reads.contains("spot_cos_inner"));

    // The flat-input build: the vertex stage copies the range and the inner cosine, the fragment
    // stage still reads no block.
    for (toml, member) in [
        (
            spot.replace("cutoff = 30", "cutoff = 30\nrange = 8"),
            "range",
        ),
        (
            spot.replace("cutoff = 30", "cutoff = 30\ninner_cutoff = 20"),
            "spot_cos_inner",
        ),
    ] {
        let (interface, vertex, fragment) = own_stages(&toml);
        assert!(
            matches!(interface, LitInterface::Fragment { flat_lights: 1, .. }),
            "{interface:?}"
        );
        assert!(vertex.members_read(LIGHT_BINDING, "Light").contains(member));
        assert_eq!(fragment.block_variables(), 0, "{interface:?}");
        assert_eq!(fragment.count(OP_FDIV), 2, "{member}");
    }
}
