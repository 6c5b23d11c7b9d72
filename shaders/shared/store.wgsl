// Sample `i`'s value and the derivatives asked for (`DERIVATIVES`), `ELEMENTS` stores an
// array: what every evaluating kernel (shaders/eval.wgsl, at.wgsl, place.wgsl) writes, into
// the `points`, `derivatives` and `second_derivatives` bindings each declares. Put after
// the per-dim prelude of src/gpu/pipelines.rs, which defines `Vec`, `ELEMENTS` and
// `element`.
fn store(i: u32, value: Vec, derivative: Vec, second: Vec) {
    for (var c = 0u; c < ELEMENTS; c++) {
        points[i * ELEMENTS + c] = element(value, c);
    }
    if DERIVATIVES >= 1u {
        for (var c = 0u; c < ELEMENTS; c++) {
            derivatives[i * ELEMENTS + c] = element(derivative, c);
        }
    }
    if DERIVATIVES >= 2u {
        for (var c = 0u; c < ELEMENTS; c++) {
            second_derivatives[i * ELEMENTS + c] = element(second, c);
        }
    }
}

