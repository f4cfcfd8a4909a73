// sdfc tracer, the hit's shading with a loop per phase (after trace.frag):
// the normal taps, a shadow ray per light and the occlusion samples each call
// the scene, the way a shader author writes it by hand.  The browser's
// targets (codegen.PROBE_TARGETS has the others).

// The soft-shadow factor of the ray from spos along ldir, ldist long, and the
// evaluations it used (see sdc_shadow_step).
float sdc_shadow(vec3 spos, vec3 ldir, float ldist, inout int evals) {
    float st = SDC_SHADOW_START;
    float shade = 1.0;
    for (int i = 0; i < sdc_shadow_steps; i++) {
        vec3 q = spos + ldir * st;
        float f = sdc_dist(q);
        evals++;
        if (sdc_shadow_step(q, ldir, f, st, shade)) return 0.0;
        if (st > ldist) break;
    }
    return clamp(shade, 0.0, 1.0);
}

// Light k at pos seen along rd, shaded by the soft-shadow ray from spos.
vec3 sdc_lit_by(int k, vec3 pos, vec3 spos, vec3 nrm, vec3 rd, vec3 base, inout int evals) {
    float shade = sdc_shadow(spos, sdc_light_dir(k, spos), sdc_light_dist(k, spos), evals);
    return sdc_light_term(k, pos, nrm, rd, base, shade);
}

// The sum of sdc_lit_by over the lights in order, written by the compiler
// after this file (sdfc/glsl/codegen.py, WRITTEN_OUT_LIGHTS): a call per light
// (the light's index a constant, which some compilers do not make of a loop
// counter), or a loop over them (one copy of the shadow ray's march).
vec3 sdc_lighting(vec3 pos, vec3 spos, vec3 nrm, vec3 rd, vec3 base, inout int evals);

// The six normal taps f(pos +- hs e_i) (sdc_tap), summed per axis: grad their
// differences, fsum their sums.  Written by the compiler after this file
// (sdfc/glsl/codegen.py): a loop, or the six calls written out.
void sdc_normal_taps(vec3 pos, float hs, out vec3 grad, out vec3 fsum);

// sdc_shade_hit of trace.frag: the taps (sdc_normal_taps), the shadow rays
// (sdc_lighting), the occlusion samples.
void sdc_shade_hit(vec3 pos, vec3 rd, float h, float hs, float f0, inout int evals,
                   inout vec3 nrm, inout vec2 curv, inout vec3 base, inout vec3 lit,
                   inout float ao) {
    vec3 grad;
    vec3 fsum;
    sdc_normal_taps(pos, hs, grad, fsum);
    evals += 6;
    nrm = dot(grad, grad) > 0.0 ? normalize(grad) : -rd;
#ifdef SDC_CURVATURE
    curv = sdc_hessian_curvatures(pos, hs, grad, fsum, f0, evals);
#endif
    base = sdc_shading == SDC_SHADING_CURVATURE ? sdc_curvature_color(curv.x)
                                                : sdc_surface_color(sdc_scene(pos));
    // Lights, each with a soft-shadow ray from just off the surface.
    lit = sdc_lighting(pos, pos + nrm * (2.0 * h), nrm, rd, base, evals);
    if (sdc_ao_samples > 0) {
        float occ = 0.0;
        float weight = 1.0;  // SDC_AO_DECAY^k, a running product as in the reference
        for (int k = 0; k < sdc_ao_samples; k++) {
            float hk = sdc_ao_height(k);
            occ += (hk - sdc_dist(pos + nrm * hk)) * weight;
            weight *= SDC_AO_DECAY;
        }
        evals += sdc_ao_samples;
        ao = clamp(1.0 - SDC_AO_STRENGTH * occ, 0.0, 1.0);
    }
}
