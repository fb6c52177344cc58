//! A fragment shader's outputs, edited in its SPIR-V words: the one colour output moved to
//! another location, or the outputs a pipeline does not draw taken out of its interface.
//!
//! In a dynamic-rendering scope, fragment output location `i` writes colour attachment `i`, and
//! GLSL fixes the location at compile time. illum's lit shaders write location 0; a host whose
//! scope has several colour attachments names the one illum writes. Rather than compile every
//! lit variant once per possible location (8×) at build time, the module is made from a copy of
//! the words with the output's `Location` decoration changed: one literal in one instruction.
//!
//! A build with several outputs (the AOV builds, `ILLUM_AOV`) declares every output at its fixed
//! location and writes only those a specialisation constant turns on. The validation layer still
//! warns about a declared output with no attachment, and a render pass with an attachment per
//! possible output would make a scene pay for outputs it did not ask for; so the outputs not
//! drawn become `Private` variables: their stores stay valid and write nothing anyone reads.
//!
//! SPIR-V layout (specification §2.3): a five-word header, then instructions whose first word is
//! `word_count << 16 | opcode`. `OpVariable` (59) is `result type, result id, storage class`;
//! `OpDecorate` (71) is `target id, decoration, literals…`; `Location` is decoration 30 and the
//! `Output` storage class is 3.

use crate::{Error, Result};

const HEADER_WORDS: usize = 5;
const OP_TYPE_POINTER: u32 = 32;
const OP_VARIABLE: u32 = 59;
const OP_DECORATE: u32 = 71;
const DECORATION_LOCATION: u32 = 30;
const STORAGE_OUTPUT: u32 = 3;
const STORAGE_PRIVATE: u32 = 6;

/// The instructions of `words` after the header, as (offset of the first word, opcode, length).
fn instructions(words: &[u32]) -> Result<Vec<(usize, u32, usize)>> {
    let mut found = Vec::new();
    let mut at = HEADER_WORDS;
    while at < words.len() {
        let (count, opcode) = ((words[at] >> 16) as usize, words[at] & 0xffff);
        if count == 0 || at + count > words.len() {
            return Err(Error::Internal(
                "malformed SPIR-V: an instruction overruns the module",
            ));
        }
        found.push((at, opcode, count));
        at += count;
    }
    Ok(found)
}

/// `words` with the one output variable's `Location` set to `location`. An error if the module
/// has no output variable with a location, or more than one (a multiple-target shader).
pub(crate) fn with_output_location(words: &[u32], location: u32) -> Result<Vec<u32>> {
    if words.len() < HEADER_WORDS || words[0] != 0x0723_0203 {
        return Err(Error::Internal("not a SPIR-V module"));
    }
    let instructions = instructions(words)?;
    let outputs: Vec<u32> = instructions
        .iter()
        .filter(|&&(at, opcode, count)| {
            opcode == OP_VARIABLE && count >= 4 && words[at + 3] == STORAGE_OUTPUT
        })
        .map(|&(at, _, _)| words[at + 2])
        .collect();
    let decorations: Vec<usize> = instructions
        .iter()
        .filter(|&&(at, opcode, count)| {
            opcode == OP_DECORATE
                && count == 4
                && words[at + 2] == DECORATION_LOCATION
                && outputs.contains(&words[at + 1])
        })
        .map(|&(at, _, _)| at + 3)
        .collect();
    let [literal] = decorations[..] else {
        return Err(Error::Internal(
            "a fragment shader to relocate must have exactly one located output",
        ));
    };
    let mut patched = words.to_vec();
    patched[literal] = location;
    Ok(patched)
}

/// `words` with every output variable whose `Location` fails `keep` turned into a `Private`
/// variable without a location (a new `OpTypePointer Private` per pointee type, placed after the
/// `Output` pointer it mirrors). SPIR-V 1.4 and later list private variables in the entry point's
/// interface too, so the `OpEntryPoint` stays as it is; older modules are refused.
pub(crate) fn without_outputs(words: &[u32], keep: impl Fn(u32) -> bool) -> Result<Vec<u32>> {
    if words.len() < HEADER_WORDS || words[0] != 0x0723_0203 {
        return Err(Error::Internal("not a SPIR-V module"));
    }
    if words[1] < 0x0001_0400 {
        return Err(Error::Internal(
            "outputs are taken out of SPIR-V 1.4 or later only",
        ));
    }
    let instructions = instructions(words)?;
    let location_of = |id: u32| {
        instructions.iter().find_map(|&(at, opcode, count)| {
            (opcode == OP_DECORATE
                && count == 4
                && words[at + 1] == id
                && words[at + 2] == DECORATION_LOCATION)
                .then_some((at, words[at + 3]))
        })
    };
    // (variable's offset, its Location decoration's offset) of every output to take out.
    let mut dropped = Vec::new();
    for &(at, opcode, count) in &instructions {
        if opcode == OP_VARIABLE && count >= 4 && words[at + 3] == STORAGE_OUTPUT {
            if let Some((decoration, location)) = location_of(words[at + 2]) {
                if !keep(location) {
                    dropped.push((at, decoration));
                }
            }
        }
    }
    if dropped.is_empty() {
        return Ok(words.to_vec());
    }
    let mut bound = words[3];
    // Per Output pointer type of a dropped variable: the Private pointer made for it.
    let mut private_of: Vec<(u32, u32)> = Vec::new();
    for &(at, _) in &dropped {
        let pointer = words[at + 1];
        if !private_of.iter().any(|&(output, _)| output == pointer) {
            private_of.push((pointer, bound));
            bound += 1;
        }
    }
    let mut patched = Vec::with_capacity(words.len() + 4 * private_of.len());
    patched.extend_from_slice(&words[..HEADER_WORDS]);
    patched[3] = bound;
    for &(at, opcode, count) in &instructions {
        if dropped.iter().any(|&(_, decoration)| decoration == at) {
            continue;
        }
        let start = patched.len();
        patched.extend_from_slice(&words[at..at + count]);
        if let Some(&(variable, _)) = dropped.iter().find(|&&(variable, _)| variable == at) {
            let private = private_of
                .iter()
                .find(|&&(output, _)| output == words[variable + 1])
                .map(|&(_, private)| private);
            patched[start + 1] = private.ok_or(Error::Internal("an output lost its pointer"))?;
            patched[start + 3] = STORAGE_PRIVATE;
        }
        if opcode == OP_TYPE_POINTER && count == 4 && words[at + 2] == STORAGE_OUTPUT {
            if let Some(&(_, private)) = private_of.iter().find(|&&(o, _)| o == words[at + 1]) {
                patched.extend_from_slice(&[
                    (4 << 16) | OP_TYPE_POINTER,
                    private,
                    STORAGE_PRIVATE,
                    words[at + 3],
                ]);
            }
        }
    }
    if private_of
        .iter()
        .any(|&(_, private)| !patched.contains(&private))
    {
        return Err(Error::Internal("an output's pointer type is not declared"));
    }
    Ok(patched)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inst(opcode: u32, operands: &[u32]) -> Vec<u32> {
        let mut words = vec![((operands.len() as u32 + 1) << 16) | opcode];
        words.extend_from_slice(operands);
        words
    }

    /// A module with an output variable %7 and an input %8, each at location 0.
    fn module() -> Vec<u32> {
        let mut words = vec![0x0723_0203, 0x0001_0000, 0, 9, 0];
        words.extend(inst(OP_DECORATE, &[7, DECORATION_LOCATION, 0]));
        words.extend(inst(OP_DECORATE, &[8, DECORATION_LOCATION, 0]));
        words.extend(inst(OP_VARIABLE, &[5, 7, STORAGE_OUTPUT]));
        words.extend(inst(OP_VARIABLE, &[6, 8, 1]));
        words
    }

    #[test]
    fn only_the_outputs_location_moves() {
        let words = module();
        let patched = with_output_location(&words, 3).unwrap();
        let changed: Vec<usize> = (0..words.len())
            .filter(|&i| words[i] != patched[i])
            .collect();
        assert_eq!(changed, [8]);
        assert_eq!(patched[8], 3);
    }

    #[test]
    fn two_outputs_or_a_truncated_module_are_refused() {
        let mut words = module();
        words.extend(inst(OP_DECORATE, &[9, DECORATION_LOCATION, 1]));
        words.extend(inst(OP_VARIABLE, &[5, 9, STORAGE_OUTPUT]));
        assert!(with_output_location(&words, 1).is_err());
        let mut truncated = module();
        truncated.pop();
        assert!(with_output_location(&truncated, 1).is_err());
        assert!(with_output_location(&[1, 2, 3], 1).is_err());
    }

    #[test]
    fn illums_lit_fragment_shaders_have_one_output_at_location_0() {
        for (spirv, name) in crate::gpu::shader::lit_fragment_modules() {
            let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv)).unwrap();
            let patched = with_output_location(&words, 2).unwrap_or_else(|e| panic!("{name}: {e}"));
            let moved = (0..words.len()).filter(|&i| words[i] != patched[i]).count();
            assert_eq!(moved, 1, "{name}");
        }
    }

    #[test]
    fn outputs_not_kept_become_private_with_no_location() {
        // %3 = OpTypePointer Output %2; %7 output at location 0, %8 output at location 4; bound 9.
        let mut words = vec![0x0723_0203, 0x0001_0600, 0, 9, 0];
        words.extend(inst(OP_DECORATE, &[7, DECORATION_LOCATION, 0]));
        words.extend(inst(OP_DECORATE, &[8, DECORATION_LOCATION, 4]));
        words.extend(inst(OP_TYPE_POINTER, &[3, STORAGE_OUTPUT, 2]));
        words.extend(inst(OP_VARIABLE, &[3, 7, STORAGE_OUTPUT]));
        words.extend(inst(OP_VARIABLE, &[3, 8, STORAGE_OUTPUT]));
        let patched = without_outputs(&words, |location| location == 0).unwrap();
        let mut expected = vec![0x0723_0203, 0x0001_0600, 0, 10, 0];
        expected.extend(inst(OP_DECORATE, &[7, DECORATION_LOCATION, 0]));
        expected.extend(inst(OP_TYPE_POINTER, &[3, STORAGE_OUTPUT, 2]));
        expected.extend(inst(OP_TYPE_POINTER, &[9, STORAGE_PRIVATE, 2]));
        expected.extend(inst(OP_VARIABLE, &[3, 7, STORAGE_OUTPUT]));
        expected.extend(inst(OP_VARIABLE, &[9, 8, STORAGE_PRIVATE]));
        assert_eq!(patched, expected);
        assert_eq!(without_outputs(&words, |_| true).unwrap(), words);
        let mut old = words.clone();
        old[1] = 0x0001_0300;
        assert!(without_outputs(&old, |_| false).is_err());
    }
}
