// sdfc tracer, the hit's shading in one loop (after trace.frag), the render
// programs' (codegen.PROBE_TARGETS): probe 0 is the six normal taps, probes
// 1..SDC_LIGHTS a shadow ray each, the last the occlusion samples, and each
// step of any probe makes the one call of the scene.  Lanes of a SIMD group
// take the probes in step, so they share the call without the branches of
// a state machine.  The points, values, sums and counts are those of
// hit_phases.glsl's loops (sdc_normal_taps, sdc_shadow, the occlusion loop),
// in the same order: the same pictures bit for bit.

// sdc_shade_hit of trace.frag.
void sdc_shade_hit(vec3 pos, vec3 rd, float h, float hs, float f0, inout int evals,
                   inout vec3 nrm, inout vec2 curv, inout vec3 base, inout vec3 lit,
                   inout float ao) {
    vec3 grad = vec3(0.0);
    vec3 fsum = vec3(0.0);
    vec3 spos = pos;
    float occ = 0.0;
    float weight = 1.0;  // SDC_AO_DECAY^k, a running product as in the reference
    // The colour lookup comes before the loop: inside it (at probe 1, with
    // the curvature colour) llvmpipe drew the showcase 2x slower.
    if (sdc_shading != SDC_SHADING_CURVATURE) base = sdc_surface_color(sdc_scene(pos));
    for (int p = 0; p < SDC_LIGHTS + 2; p++) {
        bool shadow = p > 0 && p <= SDC_LIGHTS;
        if (p == 1) {  // the taps are in: the normal, and curvature
            evals += 6;
            nrm = dot(grad, grad) > 0.0 ? normalize(grad) : -rd;
#ifdef SDC_CURVATURE
            curv = sdc_hessian_curvatures(pos, hs, grad, fsum, f0, evals);
#endif
            if (sdc_shading == SDC_SHADING_CURVATURE) base = sdc_curvature_color(curv.x);
            // Shadow rays start just off the surface.
            spos = pos + nrm * (2.0 * h);
        }
        int count = 6;
        vec3 ldir = vec3(0.0);
        float ldist = 0.0;
        if (shadow) {
            ldir = sdc_light_dir(p - 1, spos);
            ldist = sdc_light_dist(p - 1, spos);
            count = sdc_shadow_steps;
        } else if (p > 0) {
            count = sdc_ao_samples;
        }
        float st = SDC_SHADOW_START;
        float shade = 1.0;
        bool blocked = false;
        for (int i = 0; i < count; i++) {
            float hk = 0.0;
            vec3 q;
            if (p == 0) {
                q = pos + sdc_tap(i) * hs;
            } else if (shadow) {
                q = spos + ldir * st;
            } else {
                hk = sdc_ao_height(i);
                q = pos + nrm * hk;
            }
            float f = sdc_dist(q);
            if (p == 0) {
                grad = sdc_add_at(grad, i >> 1, (i & 1) == 0 ? f : -f);
                fsum = sdc_add_at(fsum, i >> 1, f);
            } else if (shadow) {
                evals++;
                if (sdc_shadow_step(q, ldir, f, st, shade)) {
                    blocked = true;
                    break;
                }
                if (st > ldist) break;
            } else {
                occ += (hk - f) * weight;
                weight *= SDC_AO_DECAY;
            }
        }
        if (shadow)
            lit += sdc_light_term(p - 1, pos, nrm, rd, base, blocked ? 0.0 : clamp(shade, 0.0, 1.0));
    }
    if (sdc_ao_samples > 0) {
        evals += sdc_ao_samples;
        ao = clamp(1.0 - SDC_AO_STRENGTH * occ, 0.0, 1.0);
    }
}
