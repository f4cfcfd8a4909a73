// sdfc tracer, one loop per phase: the march, then at a hit the normal taps,
// the Hessian's mixed taps (curvature), a shadow ray per light and the
// occlusion samples, each phase with a call of the scene of its own, the way
// a shader author writes a tracer by hand (sdc_shade_hit, written after this
// file: hit_phases.glsl), or those of the hit in one loop sharing a call
// (hit_probes.glsl; codegen.PROBE_TARGETS).  Every phase but the colour
// lookup at the hit calls sdc_dist(), the distance-only variant of the scene
// that the compiler writes beside sdc_scene().  Scene functions too long to
// be inlined at each of these call sites use trace_compact.frag instead (see
// sdfc/glsl/codegen.py, COMPACT_SIZE).
//
// Inputs: the uniforms (or, in the Shadertoy export, constants) of
// sdfc/glsl/codegen.py's TRACE_UNIFORMS, declared by the target before this file;
// shade.glsl before it holds the shading rules.  The target's main() (or
// mainImage()) calls sdc_trace() once.  The macros SDC_TRACING_<TRACER> and
// SDC_CURVATURE (codegen.mode_code) leave out what the chosen tracer or the
// absence of curvature never runs.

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

// One step of a soft-shadow ray, f the field at q = its start + ldir * st:
// the penumbra so far and st moved on; true where the ray is blocked at q.
// Penumbra and blocking read f, the step f over the global bound; segment
// tracing reads f over the local bound along the ray's next SDC_SHADOW_REACH
// for both (no surface within the reach when K is 0).
bool sdc_shadow_step(vec3 q, vec3 ldir, float f, inout float st, inout float shade) {
    float est = f;
    float stride = abs(f) * sdc_inv_lipschitz;
#ifdef SDC_TRACING_SEGMENT
    float kb = sdc_bound(q, ldir, SDC_SHADOW_REACH);
    est = kb * SDC_SHADOW_REACH > abs(f) ? f / kb : SDC_SHADOW_REACH * sign(f);
    stride = abs(est);
#endif
    shade = min(shade, SDC_SHADOW_K * est / st);
    st += clamp(stride, SDC_SHADOW_MIN_STEP, SDC_SHADOW_REACH);
    return est < sdc_epsilon * st;
}

// The height along the normal of occlusion sample k.
float sdc_ao_height(int k) {
    return SDC_AO_START + SDC_AO_SPAN * float(k) / float(max(sdc_ao_samples - 1, 1));
}

// The colour of a surface whose scene value is surf (the default where no
// node paints).
vec3 sdc_surface_color(vec4 surf) {
    return surf.y < 0.0 ? sdc_default_color : surf.yzw;
}

#ifdef SDC_CURVATURE
// Mean and Gaussian curvature at pos from the normal taps (their differences
// grad and sums fsum, hs apart) and the Hessian's twelve mixed taps: compiled
// only where curvature is asked for (a copy of the scene fewer to inline
// everywhere else).
vec2 sdc_hessian_curvatures(vec3 pos, float hs, vec3 grad, vec3 fsum, float f0,
                            inout int evals) {
    vec3 mixed = vec3(0.0);
    for (int k = 0; k < 12; k++) {
        float f = sdc_dist(pos + sdc_mixed_tap(k) * hs);
        int c = k & 3;
        mixed = sdc_add_at(mixed, k >> 2, (c == 0 || c == 3) ? f : -f);
    }
    evals += 12;
    return sdc_curvatures(grad, fsum, mixed, f0, hs);
}
#endif

// The hit's normal (with curvature where asked for), colour and mixed taps,
// then the light from each light with its soft shadow, and the occlusion:
// set from the values sdc_trace starts them at (zero, ao one).
void sdc_shade_hit(vec3 pos, vec3 rd, float h, float hs, float f0, inout int evals,
                   inout vec3 nrm, inout vec2 curv, inout vec3 base, inout vec3 lit,
                   inout float ao);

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
        sdc_shade_hit(pos, rd, h, hs, m.f, evals, nrm, curv, base, lit, ao);
    }
    out_color = vec4(sdc_pixel(m.hit, rd, base, ao, lit), m.hit ? 1.0 : 0.0);
    out_geom = vec4(nrm, m.t);
    out_stats = vec4(float(m.steps), float(m.cut ? -evals : evals), curv);
}
