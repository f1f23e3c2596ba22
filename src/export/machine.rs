//! hexacal's machine TOML of the identified model: the nominal machine's file with the base
//! joints `Q + ΔQ` and `strut_length_offsets_um` carrying ΔL. Loaded as `--machine`, it is the
//! calibrated model a new calibration starts from; as `--controller`, the model the simulated
//! controller runs.

use super::{ExportInput, header_lines};

/// The TOML text.
pub fn write(input: &ExportInput<'_>) -> String {
    let header = header_lines(input, "the identified machine model").join("\n");
    input.machine.to_toml_with(input.params, &header)
}
