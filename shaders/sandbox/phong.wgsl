// The Phong illumination model (eq. 2.14), imported by name:
// `#import sandbox::phong::{phong_terms, phong_shade}`.
//   L = k_a I_a + k_d (n.l) I_d + k_s (r.v)^p I_s,  r = 2 (n.l) n - l,
// or Blinn's (n.h)^p with h the unit half vector of l and v. n, l and v are unit vectors: the
// normal, towards the light and towards the eye. The CPU references are src/intro/phong.rs and
// src/deferred/npr.rs.
#define_import_path sandbox::phong

// The two light-dependent factors of eq. 2.14.
struct PhongTerms {
    // max(n.l, 0)
    diffuse: f32,
    // (r.v)^p or (n.h)^p; zero where the light is behind the surface.
    specular: f32,
}

// Phong's terms: the specular lobe around the mirror direction r of l.
fn phong_terms(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, shininess: f32) -> PhongTerms {
    let ndotl = dot(n, l);
    var t = PhongTerms(max(ndotl, 0.0), 0.0);
    if ndotl > 0.0 {
        let r = 2.0 * ndotl * n - l;
        t.specular = pow(max(dot(r, v), 0.0), shininess);
    }
    return t;
}

// Blinn's terms: the specular lobe around the normal, measured by the half vector.
fn blinn_terms(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, shininess: f32) -> PhongTerms {
    let ndotl = dot(n, l);
    var t = PhongTerms(max(ndotl, 0.0), 0.0);
    if ndotl > 0.0 {
        t.specular = pow(max(dot(normalize(v + l), n), 0.0), shininess);
    }
    return t;
}

// Eq. 2.14 with the colours already multiplied by the light's intensities.
fn phong_shade(ambient: vec3<f32>, diffuse: vec3<f32>, specular: vec3<f32>, t: PhongTerms) -> vec3<f32> {
    return ambient + diffuse * t.diffuse + specular * t.specular;
}
