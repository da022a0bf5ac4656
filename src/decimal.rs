//! Numbers as reports give them: a value computed from single-precision data (a VRML97 SFVec3f, a
//! BVH channel read as `f32`) carries, as an `f64`, digits the data never held
//! (`-0.004050000105053186` for `-0.00405`). Reports give the shortest decimal of its `f32` instead.

/// The shortest decimal that reads back as the same `f32`, as an `f64`.
pub fn of_f32(x: f64) -> f64 {
    let short = (x as f32).to_string();
    short.parse().unwrap_or(x)
}

pub fn vec_of_f32<const N: usize>(v: [f64; N]) -> [f64; N] {
    v.map(of_f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_precision_noise_is_gone() {
        assert_eq!(of_f32(-0.004050000105053186), -0.00405);
        assert_eq!(of_f32(0.8550000190734863), 0.855);
        assert_eq!(of_f32(0.0), 0.0);
        assert_eq!(
            serde_json::to_string(&vec_of_f32([-0.004050000105053186, 1.0, 1e-7])).unwrap(),
            "[-0.00405,1.0,1e-7]"
        );
    }
}
