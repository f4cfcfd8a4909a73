// sdfc tracer with one call site of the scene.  Every evaluation goes through
// the single call of sdc_scene() in the loop below: marching, the six normal
// taps, the twelve mixed taps of the Hessian (when curvature is wanted), the
// soft-shadow rays and the ambient-occlusion samples are phases of one state
// machine, so drivers that inline every call site (Mesa) inline the scene
// once.  It draws slower than trace.frag's loop per phase (4-5x on llvmpipe)
// and is used only for scene functions too long to inline several times (see
// sdfc/glsl/codegen.py, COMPACT_SIZE); the two give the same results.
//
// Inputs: the target declares, before this file, sdc_resolution, the camera
// (sdc_cam_pos, sdc_cam_right, sdc_cam_up, sdc_cam_forward), sdc_inv_lipschitz,
// sdc_epsilon, sdc_max_distance, sdc_max_steps, sdc_shadow_steps,
// sdc_ao_samples, sdc_ambient, sdc_default_color, sdc_bg_top, sdc_bg_bottom,
// sdc_light_pos[], sdc_light_color[], SDC_LIGHTS, and the tracer's choice and
// parameters sdc_tracer (0 march, 1 sphere, 2 enhanced, 3 segment),
// sdc_relaxation, sdc_march_step, sdc_refine_steps, sdc_growth, sdc_max_segment
// (the longest candidate segment), the scene's
// bounding box sdc_box_lo, sdc_box_hi, the shading mode sdc_shading (0 colour,
// 1 curvature), the Hessian's tap step sdc_hessian_step (0: no curvature),
// sdc_curvature_scale and the sub-pixel offset of the rays sdc_subpixel (in
// pixels, from the pixel centre): uniforms in the glsl and
// webgl2 targets, constants (and camera variables) in the Shadertoy one.
// Each target's own main() (or mainImage()) calls sdc_trace() once.

const int SDC_MARCH = 0;
const int SDC_NORMAL = 1;
const int SDC_SHADOW = 2;
const int SDC_AO = 3;
const int SDC_DONE = 4;
const int SDC_REFINE = 5;
const int SDC_HESSIAN = 6;

// Traces the ray through pixel centre `frag` (window coordinates, origin at
// the bottom left) moved by sdc_subpixel.  out_color: rgb, a = 1 on a hit;
// out_geom: normal and the ray distance where tracing stopped (hit or not);
// out_stats: tracing steps, field evaluations, mean and Gaussian curvature
// (0 without a hit or with sdc_hessian_step 0).
void sdc_trace(vec2 frag, out vec4 out_color, out vec4 out_geom, out vec4 out_stats) {
    vec3 ro = sdc_cam_pos;
    vec3 rd = sdc_ray(frag);

    int phase = SDC_MARCH;
    int steps = 0;
    int evals = 0;
    int k = 0;
    float t = 0.0;
    vec3 pos = ro;
    vec4 surf = vec4(0.0);
    vec3 grad = vec3(0.0);
    // Curvature: the tap step hs (h, or sdc_hessian_step if larger), the sums
    // f(p + hs e_i) + f(p - hs e_i), the mixed sums (xy, xz, yz) and H, K.
    float hs = 0.0;
    vec3 fsum = vec3(0.0);
    vec3 mixed = vec3(0.0);
    float hmean = 0.0;
    float kgauss = 0.0;
    vec3 nrm = vec3(0.0);
    vec3 base = vec3(0.0);
    vec3 lit = vec3(0.0);
    float h = 0.0;
    float st = 0.0;
    float shade = 1.0;
    int sstep = 0;
    vec3 spos = vec3(0.0);
    vec3 ldir = vec3(0.0);
    float ldist = 0.0;
    float occ = 0.0;
    float aow = 1.0;  // the weight SDC_AO_DECAY^k of occlusion sample k
    float ao = 1.0;
    bool hit = false;
    // Tracer state: the previous march point and what was found there (the
    // field value for march, the unbounding radius for enhanced), the
    // over-relaxation factor of the step that led to t, and the bracket
    // [lo, hi] of a sign change.
    float tprev = 0.0;
    float fprev = 0.0;
    float relax = 1.0;
    float lo = 0.0;
    float hi = 0.0;
    float flo = 0.0;
    int refined = 0;
    // Segment tracing: the candidate segment's length and where the ray
    // leaves the scene's box (it starts where the ray enters it).
    float seg = 0.0;
    float tend = sdc_max_distance;
    if (sdc_tracer == SDC_TRACER_SEGMENT) {
        vec2 span = sdc_box_span(ro, rd, sdc_max_distance, sdc_box_lo, sdc_box_hi);
        t = span.x;
        tend = span.y;
        seg = clamp(span.y - span.x, 1e-6, sdc_max_segment);
        if (span.x > span.y) phase = SDC_DONE;
    }

    // Enough iterations for every phase; a constant expression where the
    // settings are constants (Shadertoy), as some ES compilers prefer.
    for (int i = 0; i < sdc_max_steps + 18 + SDC_LIGHTS * sdc_shadow_steps + sdc_ao_samples;
         i++) {
        if (phase == SDC_DONE) break;
        vec3 q;
        if (phase == SDC_MARCH || phase == SDC_REFINE) q = ro + rd * t;
        else if (phase == SDC_NORMAL) q = pos + sdc_tap(k) * hs;
        else if (phase == SDC_HESSIAN) q = pos + sdc_mixed_tap(k) * hs;
        else if (phase == SDC_SHADOW) q = spos + ldir * st;
        else q = pos + nrm * (SDC_AO_START + SDC_AO_SPAN * float(k) / float(max(sdc_ao_samples - 1, 1)));

        vec4 r = sdc_scene(q);
        evals++;
        // Segment tracing: the local bound along the ray's candidate segment,
        // or along the shadow ray's next SDC_SHADOW_REACH (one call site).
        float kb = 1.0;
        if (sdc_tracer == SDC_TRACER_SEGMENT && (phase == SDC_MARCH || phase == SDC_SHADOW)) {
            bool shadow = phase == SDC_SHADOW;
            kb = sdc_bound(q, shadow ? ldir : rd, shadow ? SDC_SHADOW_REACH : seg);
        }
        bool shading = false;  // the geometry of the hit is complete: shade it

        if (phase == SDC_MARCH || phase == SDC_REFINE) {
            // Shared termination rule: a hit where |f| < epsilon * t (and, for
            // segment tracing, its own distance estimate |f| / K too: its local
            // bound K may be far below 1); a miss beyond sdc_max_distance or
            // after sdc_max_steps steps.
            steps++;
            float rad = abs(r.x) * sdc_inv_lipschitz;
            bool found = abs(r.x) < sdc_epsilon * t * min(kb, 1.0);
            bool overshot = false;
            if (phase == SDC_REFINE) {
                // Bisection of the bracket; it ends on the surface.
                found = found || hi - lo < sdc_epsilon * t || refined >= sdc_refine_steps
                        || steps >= sdc_max_steps;
            } else if (sdc_tracer == SDC_TRACER_ENHANCED) {
                // The relaxed step went past where the two unbounding spheres
                // overlap, or through the surface (f changed sign): go back to
                // the safe step from the previous point.
                if (steps == 1) flo = r.x;
                overshot = relax > 1.0 && (rad + fprev < t - tprev || (r.x < 0.0) != (flo < 0.0));
                found = found && !overshot;
            }
            if (found) {
                hit = true;
                pos = q;
                surf = r;
                h = max(sdc_epsilon * t, 1e-4);
                hs = max(h, sdc_hessian_step);
                phase = SDC_NORMAL;
                k = 0;
            } else if (phase == SDC_REFINE) {
                if ((r.x < 0.0) == (flo < 0.0)) {
                    lo = t;
                    flo = r.x;
                } else {
                    hi = t;
                }
                t = 0.5 * (lo + hi);
                refined++;
            } else if (sdc_tracer == SDC_TRACER_MARCH) {
                if (steps > 1 && (r.x < 0.0) != (fprev < 0.0)) {
                    phase = SDC_REFINE;
                    lo = tprev;
                    flo = fprev;
                    hi = t;
                    t = 0.5 * (lo + hi);
                } else {
                    tprev = t;
                    fprev = r.x;
                    t += sdc_march_step;
                }
            } else if (overshot) {
                relax = 1.0;
                t = tprev + fprev;
            } else if (sdc_tracer == SDC_TRACER_SEGMENT) {
                // Step by |f| over the bound of the slope along the candidate
                // segment, at most the segment; the next candidate is the step
                // grown by sdc_growth (Galin et al. 2020).
                float stride = kb > abs(r.x) / seg ? abs(r.x) / kb : seg;
                t += stride;
                seg = min(sdc_growth * stride, sdc_max_segment);
            } else if (sdc_tracer == SDC_TRACER_ENHANCED) {
                // Over-relaxed step.  The factor, at most sdc_relaxation, is
                // the largest that keeps the next unbounding sphere overlapping
                // this one if f falls along the ray at the rate c measured over
                // the last step: 2 / (1 + c), rounded down to a sixteenth so that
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
            if (phase == SDC_MARCH && (t > tend || steps >= sdc_max_steps)) {
                phase = SDC_DONE;
            }
        } else if (phase == SDC_NORMAL) {
            grad = sdc_add_at(grad, k >> 1, (k & 1) == 0 ? r.x : -r.x);
            fsum = sdc_add_at(fsum, k >> 1, r.x);
            k++;
            if (k == 6) {
                nrm = dot(grad, grad) > 0.0 ? normalize(grad) : -rd;
                k = 0;
                if (sdc_curvature) phase = SDC_HESSIAN;
                else shading = true;
            }
        } else if (phase == SDC_HESSIAN) {
            int c = k & 3;
            mixed = sdc_add_at(mixed, k >> 2, (c == 0 || c == 3) ? r.x : -r.x);
            k++;
            if (k == 12) {
                k = 0;
                shading = true;
                vec2 curv = sdc_curvatures(grad, fsum, mixed, surf.x, hs);
                hmean = curv.x;
                kgauss = curv.y;
            }
        } else if (phase == SDC_SHADOW) {
            sstep++;
            // Penumbra and blocking read f, the step f over the global bound;
            // segment tracing reads f over the local bound along the shadow
            // ray for both (no surface within the reach when K is 0).
            float est = r.x;
            float stride = abs(r.x) * sdc_inv_lipschitz;
            if (sdc_tracer == SDC_TRACER_SEGMENT) {
                est = kb * SDC_SHADOW_REACH > abs(r.x) ? r.x / kb : SDC_SHADOW_REACH * sign(r.x);
                stride = abs(est);
            }
            shade = min(shade, SDC_SHADOW_K * est / st);
            st += clamp(stride, SDC_SHADOW_MIN_STEP, SDC_SHADOW_REACH);
            if (est < sdc_epsilon * st || st > ldist || sstep >= sdc_shadow_steps) {
                if (est < sdc_epsilon * st) shade = 0.0;
                lit += sdc_light_term(k, pos, nrm, rd, base, clamp(shade, 0.0, 1.0));
                k++;
                if (k < SDC_LIGHTS) {
                    ldir = sdc_light_dir(k, spos);
                    ldist = sdc_light_dist(k, spos);
                    st = SDC_SHADOW_START;
                    shade = 1.0;
                    sstep = 0;
                } else {
                    k = 0;
                    phase = sdc_ao_samples > 0 ? SDC_AO : SDC_DONE;
                }
            }
        } else {
            float hk = SDC_AO_START + SDC_AO_SPAN * float(k) / float(max(sdc_ao_samples - 1, 1));
            occ += (hk - r.x) * aow;
            aow *= SDC_AO_DECAY;
            k++;
            if (k >= sdc_ao_samples) {
                ao = clamp(1.0 - SDC_AO_STRENGTH * occ, 0.0, 1.0);
                phase = SDC_DONE;
            }
        }
        if (shading) {
            if (sdc_shading == SDC_SHADING_CURVATURE) base = sdc_curvature_color(hmean);
            else base = surf.y < 0.0 ? sdc_default_color : surf.yzw;
            if (sdc_shadow_steps > 0 && SDC_LIGHTS > 0) {
                phase = SDC_SHADOW;
                spos = pos + nrm * (2.0 * h);
                ldir = sdc_light_dir(0, spos);
                ldist = sdc_light_dist(0, spos);
                st = SDC_SHADOW_START;
                shade = 1.0;
                sstep = 0;
            } else {
                for (int j = 0; j < SDC_LIGHTS; j++) lit += sdc_light_term(j, pos, nrm, rd, base, 1.0);
                phase = sdc_ao_samples > 0 ? SDC_AO : SDC_DONE;
            }
        }
    }

    // A phase still open: the driver ended the loop before the tracer did.
    bool cut = phase != SDC_DONE;
    out_color = vec4(sdc_pixel(hit, rd, base, ao, lit), hit ? 1.0 : 0.0);
    out_geom = vec4(nrm, t);
    out_stats = vec4(float(steps), float(cut ? -evals : evals), hmean, kgauss);
}
