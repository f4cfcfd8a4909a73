// sdfc tracer, one loop per phase: the march, the normal taps, the Hessian's
// mixed taps (curvature), a shadow ray per light and the occlusion samples
// each have a loop of their own with its own call of the scene, the way a
// shader author writes a tracer by hand.  Every phase but the colour lookup
// at the hit calls sdc_dist(), the distance-only variant of the scene that
// the compiler writes beside sdc_scene().  Scene functions too long
// to be inlined at each of these call sites use trace_compact.frag instead
// (see sdfc/glsl/codegen.py, COMPACT_SIZE).
//
// Inputs: the uniforms (or, in the Shadertoy export, constants) of
// sdfc/glsl/codegen.py's TRACE_UNIFORMS, declared by the target before this file;
// shade.glsl before it holds the shading rules.  The target's main() (or
// mainImage()) calls sdc_trace() once.  The macros SDC_TRACING_<TRACER> and
// SDC_CURVATURE (codegen.mode_code) leave out what the chosen tracer or the
// absence of curvature never runs; the compiler writes sdc_lighting and
// sdc_normal_taps (the taps as a loop, or written out: codegen.WRITTEN_OUT_TAPS)
// after this file.

// Where tracing stopped: the ray distance and the tracing steps; the field
// there (set on a hit); whether the loop ran out of iterations without
// deciding (a driver that cut the loop short: reported, never silent).
struct sdc_march_result {
    bool hit;
    bool cut;
    float t;
    int steps;
    float f;
};

#ifdef SDC_TRACING_SPHERE
// The march phase of the sphere tracer: the loop below with the other
// tracers' state and branches taken out (SwiftShader keeps them, and drew
// the showcase 3-4% slower with them), the same steps and results.
sdc_march_result sdc_march(vec3 ro, vec3 rd) {
    sdc_march_result res = sdc_march_result(false, false, 0.0, 0, 0.0);
    float t = 0.0;
    int steps = 0;
    for (int i = 0; i < sdc_max_steps; i++) {
        float f = sdc_dist(ro + rd * t);
        steps++;
        if (abs(f) < sdc_epsilon * t) {
            res.hit = true;
            res.f = f;
            break;
        }
        t += abs(f) * sdc_inv_lipschitz;
        // The loop's bound ends the march after sdc_max_steps steps (a test
        // of the count here too drew 2-3% slower on SwiftShader).
        if (t > sdc_max_distance) break;
    }
    res.t = t;
    res.steps = steps;
    res.cut = !res.hit && !(t > sdc_max_distance || steps >= sdc_max_steps);
    return res;
}
#else
// The march phase: the tracer sdc_tracer (march with bisection of a sign
// change, sphere, enhanced, segment) under the shared termination rule: a hit
// where |f| < epsilon * t (and, for segment tracing, its own distance estimate
// |f| / K too: its local bound K may be far below 1); a miss beyond
// sdc_max_distance (the scene's box for segment tracing) or after
// sdc_max_steps steps.
sdc_march_result sdc_march(vec3 ro, vec3 rd) {
    sdc_march_result res = sdc_march_result(false, false, 0.0, 0, 0.0);
    float tend = sdc_max_distance;
    // Segment tracing: the candidate segment's length; the ray runs through
    // the scene's box only.
    float seg = 0.0;
    if (sdc_tracer == SDC_TRACER_SEGMENT) {
        vec2 span = sdc_box_span(ro, rd, sdc_max_distance, sdc_box_lo, sdc_box_hi);
        res.t = span.x;
        tend = span.y;
        seg = clamp(span.y - span.x, 1e-6, sdc_max_segment);
        if (span.x > span.y) return res;
    }
    // The previous march point and what was found there (the field value for
    // march, the unbounding radius for enhanced), the over-relaxation factor
    // of the step that led to t, and the bracket [lo, hi] of a sign change.
    float tprev = 0.0;
    float fprev = 0.0;
    float relax = 1.0;
    float lo = 0.0;
    float hi = 0.0;
    float flo = 0.0;
    int refined = 0;
    bool refining = false;
    float t = res.t;
    int steps = 0;
    for (int i = 0; i < sdc_max_steps; i++) {
        vec3 q = ro + rd * t;
        float f = sdc_dist(q);
        steps++;
        float kb = 1.0;
        if (sdc_tracer == SDC_TRACER_SEGMENT) kb = sdc_bound(q, rd, seg);
        float rad = abs(f) * sdc_inv_lipschitz;
        bool found = abs(f) < sdc_epsilon * t * min(kb, 1.0);
        bool overshot = false;
        if (refining) {
            // Bisection of the bracket; it ends on the surface.
            found = found || hi - lo < sdc_epsilon * t || refined >= sdc_refine_steps
                    || steps >= sdc_max_steps;
        } else if (sdc_tracer == SDC_TRACER_ENHANCED) {
            // The relaxed step went past where the two unbounding spheres
            // overlap, or through the surface (f changed sign): go back to
            // the safe step from the previous point.
            if (steps == 1) flo = f;
            overshot = relax > 1.0 && (rad + fprev < t - tprev || (f < 0.0) != (flo < 0.0));
            found = found && !overshot;
        }
        if (found) {
            res.hit = true;
            res.f = f;
            break;
        }
        if (refining) {
            if ((f < 0.0) == (flo < 0.0)) {
                lo = t;
                flo = f;
            } else {
                hi = t;
            }
            t = 0.5 * (lo + hi);
            refined++;
        } else if (sdc_tracer == SDC_TRACER_MARCH) {
            if (steps > 1 && (f < 0.0) != (fprev < 0.0)) {
                refining = true;
                lo = tprev;
                flo = fprev;
                hi = t;
                t = 0.5 * (lo + hi);
            } else {
                tprev = t;
                fprev = f;
                t += sdc_march_step;
            }
        } else if (overshot) {
            relax = 1.0;
            t = tprev + fprev;
        } else if (sdc_tracer == SDC_TRACER_SEGMENT) {
            // Step by |f| over the bound of the slope along the candidate
            // segment, at most the segment; the next candidate is the step
            // grown by sdc_growth (Galin et al. 2020).
            float stride = kb > abs(f) / seg ? abs(f) / kb : seg;
            t += stride;
            seg = min(sdc_growth * stride, sdc_max_segment);
        } else if (sdc_tracer == SDC_TRACER_ENHANCED) {
            // Over-relaxed step.  The factor, at most sdc_relaxation, is the
            // largest that keeps the next unbounding sphere overlapping this
            // one if f falls along the ray at the rate c measured over the
            // last step: 2 / (1 + c), rounded down to a sixteenth so that
            // rounding differences between devices rarely change it.  No
            // relaxation before a rate is known.
            relax = 1.0;
            if (t > tprev) {
                float c = clamp((fprev - rad) / (t - tprev), 0.0, 1.0);
                relax = min(sdc_relaxation, floor(SDC_RELAX_STEPS / (1.0 + c)) * SDC_RELAX_GRAIN);
            }
            tprev = t;
            fprev = rad;
            t += relax * rad;
        } else {
            t += rad;
        }
        if (!refining && (t > tend || steps >= sdc_max_steps)) {
            res.f = f;
            break;
        }
    }
    res.t = t;
    res.steps = steps;
    // Every path above decides within sdc_max_steps iterations: otherwise the
    // driver ended the loop first.
    res.cut = !res.hit && !(t > tend || steps >= sdc_max_steps);
    return res;
}
#endif

// The soft-shadow factor of the ray from spos along ldir, ldist long, and the
// evaluations it used.  Penumbra and blocking read f, the step f over the
// global bound; segment tracing reads f over the local bound along the
// shadow ray's next SDC_SHADOW_REACH for both (no surface within the reach
// when K is 0).
float sdc_shadow(vec3 spos, vec3 ldir, float ldist, inout int evals) {
    float st = SDC_SHADOW_START;
    float shade = 1.0;
    for (int i = 0; i < sdc_shadow_steps; i++) {
        vec3 q = spos + ldir * st;
        float f = sdc_dist(q);
        evals++;
        float est = f;
        float stride = abs(f) * sdc_inv_lipschitz;
#ifdef SDC_TRACING_SEGMENT
        float kb = sdc_bound(q, ldir, SDC_SHADOW_REACH);
        est = kb * SDC_SHADOW_REACH > abs(f) ? f / kb : SDC_SHADOW_REACH * sign(f);
        stride = abs(est);
#endif
        shade = min(shade, SDC_SHADOW_K * est / st);
        st += clamp(stride, SDC_SHADOW_MIN_STEP, SDC_SHADOW_REACH);
        if (est < sdc_epsilon * st) return 0.0;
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

// Traces the ray through pixel centre `frag` (window coordinates, origin at
// the bottom left) moved by sdc_subpixel.  out_color: rgb, a = 1 on a hit;
// out_geom: normal and the ray distance where tracing stopped (hit or not);
// out_stats: tracing steps, field evaluations (negated where the march ran
// out of iterations undecided), mean and Gaussian curvature (0 without a hit
// or without sdc_curvature).
void sdc_trace(vec2 frag, out vec4 out_color, out vec4 out_geom, out vec4 out_stats) {
    vec3 ro = sdc_cam_pos;
    vec3 rd = sdc_ray(frag);
    sdc_march_result m = sdc_march(ro, rd);
    int evals = m.steps;
    vec3 nrm = vec3(0.0);
    vec2 curv = vec2(0.0);
    vec3 base = vec3(0.0);
    vec3 lit = vec3(0.0);
    float ao = 1.0;
    if (m.hit) {
        vec3 pos = ro + rd * m.t;
        // Normal: central differences h = max(epsilon t, 1e-4) apart, or
        // sdc_hessian_step apart if that is larger (curvature).
        float h = max(sdc_epsilon * m.t, 1e-4);
        float hs = max(h, sdc_hessian_step);
        vec3 grad;
        vec3 fsum;
        sdc_normal_taps(pos, hs, grad, fsum);
        evals += 6;
        nrm = dot(grad, grad) > 0.0 ? normalize(grad) : -rd;
#ifdef SDC_CURVATURE
        // The Hessian's mixed taps: compiled only where curvature is asked for
        // (a copy of the scene fewer to inline everywhere else).
        vec3 mixed = vec3(0.0);
        for (int k = 0; k < 12; k++) {
            float f = sdc_dist(pos + sdc_mixed_tap(k) * hs);
            int c = k & 3;
            mixed = sdc_add_at(mixed, k >> 2, (c == 0 || c == 3) ? f : -f);
        }
        evals += 12;
        curv = sdc_curvatures(grad, fsum, mixed, m.f, hs);
#endif
        if (sdc_shading == SDC_SHADING_CURVATURE) {
            base = sdc_curvature_color(curv.x);
        } else {
            vec4 surf = sdc_scene(pos);
            base = surf.y < 0.0 ? sdc_default_color : surf.yzw;
        }
        // Lights, each with a soft-shadow ray from just off the surface.
        lit = sdc_lighting(pos, pos + nrm * (2.0 * h), nrm, rd, base, evals);
        if (sdc_ao_samples > 0) {
            float occ = 0.0;
            float weight = 1.0;  // SDC_AO_DECAY^k, a running product as in the reference
            for (int k = 0; k < sdc_ao_samples; k++) {
                float hk = SDC_AO_START + SDC_AO_SPAN * float(k) / float(max(sdc_ao_samples - 1, 1));
                occ += (hk - sdc_dist(pos + nrm * hk)) * weight;
                weight *= SDC_AO_DECAY;
            }
            evals += sdc_ao_samples;
            ao = clamp(1.0 - SDC_AO_STRENGTH * occ, 0.0, 1.0);
        }
    }
    out_color = vec4(sdc_pixel(m.hit, rd, base, ao, lit), m.hit ? 1.0 : 0.0);
    out_geom = vec4(nrm, m.t);
    out_stats = vec4(float(m.steps), float(m.cut ? -evals : evals), curv);
}
