"""Blender Internal's shaders, restated independently in float64 from Blender 2.79's
source/blender/render/intern/source/shadeoutput.c, function by function and line by line
(plain Python on one point at a time; no IR, no model file). The tests hold the
``blender_internal`` model to these.

Vectors are 3-tuples of floats; n, l, v are unit and point away from the surface (the C
code's are all negated, which no dot product of two of them sees).
"""

import math


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def normalize(a):
    d = math.sqrt(dot(a, a))
    if d > 1e-35:  # BLI normalize_v3: a zero vector stays zero
        return (a[0] / d, a[1] / d, a[2] / d)
    return (0.0, 0.0, 0.0)


def saacos(fac):
    if fac <= -1.0:
        return math.pi
    if fac >= 1.0:
        return 0.0
    return math.acos(fac)


def half_vector(l, v):
    return normalize((l[0] + v[0], l[1] + v[1], l[2] + v[2]))


def spec(inp, hard):
    if inp >= 1.0:
        return 1.0
    if inp <= 0.0:
        return 0.0
    b1 = inp * inp
    if b1 < 0.01:
        b1 = 0.01
    if (hard & 1) == 0:
        inp = 1.0
    if hard & 2:
        inp *= b1
    b1 *= b1
    if hard & 4:
        inp *= b1
    b1 *= b1
    if hard & 8:
        inp *= b1
    b1 *= b1
    if hard & 16:
        inp *= b1
    b1 *= b1
    if b1 < 0.001:
        b1 = 0.0
    if hard & 32:
        inp *= b1
    b1 *= b1
    if hard & 64:
        inp *= b1
    b1 *= b1
    if hard & 128:
        inp *= b1
    if b1 < 0.001:
        b1 = 0.0
    if hard & 256:
        b1 *= b1
        inp *= b1
    return inp


def phong_spec(n, l, v, hard):
    h = half_vector(l, v)
    rslt = dot(h, n)
    return spec(rslt, hard) if rslt > 0.0 else 0.0


def cooktorr_spec(n, l, v, hard):
    h = half_vector(l, v)
    nh = dot(n, h)
    if nh < 0.0:
        return 0.0
    nv = dot(n, v)
    if nv < 0.0:
        nv = 0.0
    i = spec(nh, hard)
    return i / (0.1 + nv)


def blinn_spec(n, l, v, refrac, spec_power):
    if refrac < 1.0 or spec_power == 0.0:
        return 0.0
    if spec_power < 100.0:
        spec_power = math.sqrt(1.0 / spec_power)
    else:
        spec_power = 10.0 / spec_power
    h = half_vector(l, v)
    nh = dot(n, h)
    if nh < 0.0:
        return 0.0
    nv = dot(n, v)
    if nv <= 0.01:
        nv = 0.01
    nl = dot(n, l)
    if nl <= 0.01:
        return 0.0
    vh = dot(v, h)
    if vh <= 0.0:
        vh = 0.01
    a = 1.0
    b = (2.0 * nh * nv) / vh
    c = (2.0 * nh * nl) / vh
    g = 0.0
    if a < b and a < c:
        g = a
    elif b < a and b < c:
        g = b
    elif c < a and c < b:
        g = c
    p = math.sqrt((refrac * refrac) + (vh * vh) - 1.0)
    f = (((p - vh) * (p - vh)) / ((p + vh) * (p + vh))) * (
        1 + ((((vh * (p + vh)) - 1.0) * ((vh * (p + vh)) - 1.0))
             / (((vh * (p - vh)) + 1.0) * ((vh * (p - vh)) + 1.0))))
    ang = saacos(nh)
    i = f * g * math.exp(-(ang * ang) / (2.0 * spec_power * spec_power))
    return max(i, 0.0)


def toon_spec(n, l, v, size, smooth):
    h = half_vector(l, v)
    ang = saacos(dot(h, n))
    if ang < size:
        return 1.0
    if ang >= size + smooth or smooth == 0.0:
        return 0.0
    return 1.0 - ((ang - size) / smooth)


def wardiso_spec(n, l, v, rms):
    h = half_vector(l, v)
    nh = dot(n, h)
    if nh <= 0.0:
        nh = 0.001
    nv = dot(n, v)
    if nv <= 0.0:
        nv = 0.001
    nl = dot(n, l)
    if nl <= 0.0:
        nl = 0.001
    angle = math.tan(saacos(nh))
    alpha = max(rms, 0.001)
    return nl * (1.0 / (4.0 * math.pi * alpha * alpha)) * (
        math.exp(-(angle * angle) / (alpha * alpha)) / math.sqrt(nv * nl))


def toon_diff(n, l, v, size, smooth):
    ang = saacos(dot(n, l))
    if ang < size:
        return 1.0
    if ang >= size + smooth or smooth == 0.0:
        return 0.0
    return 1.0 - ((ang - size) / smooth)


def orennayar_diff(nl, n, l, v, rough):
    nv = dot(n, v)
    if nv <= 0.0:
        nv = 0.0
    realnl = dot(n, l)
    if realnl <= 0.0 or nl < 0.0:
        return 0.0
    lit_a = saacos(realnl)
    view_a = saacos(nv)
    lit_b = normalize(tuple(l[k] - realnl * n[k] for k in range(3)))
    view_b = normalize(tuple(v[k] - nv * n[k] for k in range(3)))
    t = dot(lit_b, view_b)
    if t < 0:
        t = 0.0
    if lit_a > view_a:
        a, b = lit_a, view_a
    else:
        a, b = view_a, lit_a
    big_a = 1.0 - (0.5 * ((rough * rough) / ((rough * rough) + 0.33)))
    big_b = 0.45 * ((rough * rough) / ((rough * rough) + 0.09))
    b *= 0.95
    return nl * (big_a + (big_b * t * math.sin(a) * math.tan(b)))


def minnaert_diff(nl, n, v, darkness):
    if nl <= 0.0:
        return 0.0
    nv = dot(n, v)
    if nv < 0.0:
        nv = 0.0
    if darkness <= 1.0:
        return nl * math.pow(max(nv * nl, 0.1), darkness - 1.0)
    return nl * math.pow(1.001 - nv, darkness - 1.0)


def fresnel_fac(view, vn, grad, fac):
    if fac == 0.0:
        return 1.0
    t1 = dot(view, vn)
    t2 = 1.0 + t1 if t1 > 0.0 else 1.0 - t1
    t2 = grad + (1.0 - grad) * math.pow(t2, fac)
    return min(max(t2, 0.0), 1.0)


def fresnel_diff(vn, lv, view, fac_i, fac):
    return fresnel_fac(lv, vn, fac_i, fac)


def diffuse_shader(p, n, l, v):
    """shade_one_light's 'is' (Lambert: the dot product itself)."""
    inp = dot(n, l)
    kind = p["diffuse_shader"]
    if kind == "oren_nayar":
        return orennayar_diff(inp, n, l, v, p["roughness"])
    if kind == "toon":
        return toon_diff(n, l, v, p["diffuse_toon_size"], p["diffuse_toon_smooth"])
    if kind == "minnaert":
        return minnaert_diff(inp, n, v, p["darkness"])
    if kind == "fresnel":
        return fresnel_diff(n, l, v, p["diffuse_fresnel_factor"], p["diffuse_fresnel"])
    return inp


def specular_shader(p, n, l, v):
    kind = p["specular_shader"]
    hard = int(p["specular_hardness"])
    if kind == "phong":
        return phong_spec(n, l, v, hard)
    if kind == "cooktorr":
        return cooktorr_spec(n, l, v, hard)
    if kind == "blinn":
        return blinn_spec(n, l, v, p["specular_ior"], float(hard))
    if kind == "wardiso":
        return wardiso_spec(n, l, v, p["specular_slope"])
    return toon_spec(n, l, v, p["specular_toon_size"], p["specular_toon_smooth"])


def shade_one_light(p, n, l, v, irradiance):
    """One lamp's diffuse + specular, (r, g, b): the light's visifac * lacol is E / pi in
    this project's units (irradiance: the light's E, 3 floats)."""
    is_ = diffuse_shader(p, n, l, v)
    i = max(is_, 0.0) * p["diffuse_intensity"]  # 'if (i > 0) i *= visifac * refl'
    specfac = specular_shader(p, n, l, v)
    t = p["specular_intensity"] * specfac
    return tuple(irradiance[k] / math.pi * (i * p["diffuse_color"][k]
                                             + t * p["specular_color"][k]) for k in range(3))


# --------------------------------------------------------------------------------------
# Ramps: texture.c do_colorband, key.c key_curve_position_weights, material.c ramp_blend,
# math_color.c rgb_to_hsv / hsv_to_rgb, shadeoutput.c add_to_diffuse / do_specular_ramp /
# ramp_diffuse_result / ramp_spec_result. A band is a list of stops (pos, (r, g, b, a)),
# sorted, as colorband_update_sort leaves it.
# --------------------------------------------------------------------------------------

INTERPOLATIONS = ("ease", "cardinal", "linear", "b_spline", "constant")
BLENDS = ("mix", "add", "multiply", "subtract", "screen", "divide", "difference", "darken",
          "lighten", "overlay", "dodge", "burn", "hue", "saturation", "value", "color",
          "soft_light", "linear_light")
LUMA = (0.2126, 0.7152, 0.0722)  # 2.79's config.ocio luma, IMB_colormanagement_get_luminance


def luminance(rgb):
    return LUMA[0] * rgb[0] + LUMA[1] * rgb[1] + LUMA[2] * rgb[2]


def key_curve_position_weights(t, kind):
    t2 = t * t
    t3 = t2 * t
    if kind == "cardinal":
        fc = 0.71
        return [-fc * t3 + 2.0 * fc * t2 - fc * t,
                (2.0 - fc) * t3 + (fc - 3.0) * t2 + 1.0,
                (fc - 2.0) * t3 + (3.0 - 2.0 * fc) * t2 + fc * t,
                fc * t3 - fc * t2]
    return [-0.16666666 * t3 + 0.5 * t2 - 0.5 * t + 0.16666666,
            0.5 * t3 - t2 + 0.66666666,
            -0.5 * t3 + 0.5 * t2 + 0.5 * t + 0.16666666,
            0.16666666 * t3]


def do_colorband(band, interpolation, x):
    """(r, g, b, a): do_colorband with color_mode RGB, line by line."""
    data = [(float(pos), tuple(float(c) for c in rgba)) for pos, rgba in band]
    tot = len(data)
    clamp = lambda v: min(max(v, 0.0), 1.0)
    if tot == 1:
        return data[0][1]
    if x <= data[0][0] and interpolation in ("linear", "ease"):
        return data[0][1]
    a = 0
    while a < tot and not (data[a][0] > x):  # the first pos > in
        a += 1
    if a == tot:
        cbd2 = data[a - 1]
        cbd1 = (1.0, cbd2[1])  # 'right', a copy at 1
    elif a == 0:
        cbd1 = data[0]
        cbd2 = (0.0, cbd1[1])  # 'left', a copy at 0
    else:
        cbd1, cbd2 = data[a], data[a - 1]
    if x >= cbd1[0] and interpolation in ("linear", "ease"):
        return cbd1[1]
    if cbd2[0] != cbd1[0]:
        fac = (x - cbd1[0]) / (cbd2[0] - cbd1[0])
    else:
        fac = 0.0 if a != tot else 1.0
    if interpolation == "constant":
        return cbd2[1]
    if interpolation in ("b_spline", "cardinal"):
        cbd0 = cbd1 if a >= tot - 1 else data[a + 1]
        cbd3 = cbd2 if a < 2 else data[a - 2]
        fac = clamp(fac)
        t = key_curve_position_weights(fac, interpolation)
        return tuple(clamp(t[3] * cbd3[1][k] + t[2] * cbd2[1][k] + t[1] * cbd1[1][k]
                           + t[0] * cbd0[1][k]) for k in range(4))
    if interpolation == "ease":
        mfac = fac * fac
        fac = 3.0 * mfac - 2.0 * mfac * fac
    mfac = 1.0 - fac
    return tuple(mfac * cbd1[1][k] + fac * cbd2[1][k] for k in range(4))


def rgb_to_hsv(r, g, b):
    k = 0.0
    if g < b:
        g, b = b, g
        k = -1.0
    min_gb = b
    if r < g:
        r, g = g, r
        k = -2.0 / 6.0 - k
        min_gb = min(g, b)
    chroma = r - min_gb
    return (abs(k + (g - b) / (6.0 * chroma + 1e-20)), chroma / (r + 1e-20), r)


def hsv_to_rgb(h, s, v):
    nr = min(max(abs(h * 6.0 - 3.0) - 1.0, 0.0), 1.0)
    ng = min(max(2.0 - abs(h * 6.0 - 2.0), 0.0), 1.0)
    nb = min(max(2.0 - abs(h * 6.0 - 4.0), 0.0), 1.0)
    return (((nr - 1.0) * s + 1.0) * v, ((ng - 1.0) * s + 1.0) * v, ((nb - 1.0) * s + 1.0) * v)


def ramp_blend(kind, r_col, fac, col):
    """material.c ramp_blend: r_col the current colour, col the band's; a new list."""
    r = list(r_col)
    facm = 1.0 - fac
    if kind == "mix":
        return [facm * r[i] + fac * col[i] for i in range(3)]
    if kind == "add":
        return [r[i] + fac * col[i] for i in range(3)]
    if kind == "multiply":
        return [r[i] * (facm + fac * col[i]) for i in range(3)]
    if kind == "screen":
        return [1.0 - (facm + fac * (1.0 - col[i])) * (1.0 - r[i]) for i in range(3)]
    if kind == "overlay":
        return [r[i] * (facm + 2.0 * fac * col[i]) if r[i] < 0.5
                else 1.0 - (facm + 2.0 * fac * (1.0 - col[i])) * (1.0 - r[i]) for i in range(3)]
    if kind == "subtract":
        return [r[i] - fac * col[i] for i in range(3)]
    if kind == "divide":
        return [facm * r[i] + fac * r[i] / col[i] if col[i] != 0.0 else r[i] for i in range(3)]
    if kind == "difference":
        return [facm * r[i] + fac * abs(r[i] - col[i]) for i in range(3)]
    if kind == "darken":
        return [min(r[i], col[i]) * fac + r[i] * facm for i in range(3)]
    if kind == "lighten":
        return [fac * col[i] if fac * col[i] > r[i] else r[i] for i in range(3)]
    if kind == "dodge":
        for i in range(3):
            if r[i] != 0.0:
                tmp = 1.0 - fac * col[i]
                if tmp <= 0.0:
                    r[i] = 1.0
                else:
                    tmp = r[i] / tmp
                    r[i] = 1.0 if tmp > 1.0 else tmp
        return r
    if kind == "burn":
        for i in range(3):
            tmp = facm + fac * col[i]
            if tmp <= 0.0:
                r[i] = 0.0
            else:
                tmp = 1.0 - (1.0 - r[i]) / tmp
                r[i] = 0.0 if tmp < 0.0 else (1.0 if tmp > 1.0 else tmp)
        return r
    if kind in ("hue", "color"):
        col_h, col_s, col_v = rgb_to_hsv(*col[:3])
        if col_s != 0:
            r_h, r_s, r_v = rgb_to_hsv(*r)
            tmp = hsv_to_rgb(col_h, r_s if kind == "hue" else col_s, r_v)
            return [facm * r[i] + fac * tmp[i] for i in range(3)]
        return r
    if kind == "saturation":
        r_h, r_s, r_v = rgb_to_hsv(*r)
        if r_s != 0:
            col_h, col_s, col_v = rgb_to_hsv(*col[:3])
            return list(hsv_to_rgb(r_h, facm * r_s + fac * col_s, r_v))
        return r
    if kind == "value":
        r_h, r_s, r_v = rgb_to_hsv(*r)
        col_h, col_s, col_v = rgb_to_hsv(*col[:3])
        return list(hsv_to_rgb(r_h, r_s, facm * r_v + fac * col_v))
    if kind == "soft_light":
        out = []
        for i in range(3):
            scr = 1.0 - (1.0 - col[i]) * (1.0 - r[i])
            out.append(facm * r[i] + fac * (((1.0 - r[i]) * col[i] * r[i]) + (r[i] * scr)))
        return out
    if kind == "linear_light":
        return [r[i] + fac * (2.0 * (col[i] - 0.5)) if col[i] > 0.5
                else r[i] + fac * (2.0 * col[i] - 1.0) for i in range(3)]
    raise KeyError(kind)


def _ramped(p, which, base, fac_in):
    """The band of ``which`` ('diffuse' or 'specular') read at fac_in, blended into base."""
    col = do_colorband(p[f"{which}_ramp"], p[f"{which}_ramp_interpolation"], fac_in)
    return ramp_blend(p[f"{which}_ramp_blend"], base, col[3] * p[f"{which}_ramp_factor"], col)


def shade_one_light_ramps(p, n, l, v, irradiance):
    """shade_one_light with add_to_diffuse's and do_specular_ramp's per-light ramps: one
    lamp's (diffuse, specular), each (r, g, b); lacol * visifac is E / pi."""
    lacol = tuple(e / math.pi for e in irradiance)  # visifac * lacol
    is_ = diffuse_shader(p, n, l, v)
    diff = [0.0, 0.0, 0.0]
    i = is_ * p["diffuse_intensity"] if is_ > 0.0 else is_
    if i > 0.0:
        rgb = [i * c for c in lacol]
        color = p["diffuse_color"]
        if p["use_diffuse_ramp"] and p["diffuse_ramp_input"] != "result":
            fac = {"energy": luminance(rgb), "shader": is_, "normal": dot(v, n)}[
                p["diffuse_ramp_input"]]
            color = _ramped(p, "diffuse", color, fac)
        diff = [rgb[k] * color[k] for k in range(3)]
    specfac = specular_shader(p, n, l, v)
    t = p["specular_intensity"] * specfac  # visifac is in lacol here
    spec_col = p["specular_color"]
    if p["use_specular_ramp"] and p["specular_ramp_input"] != "result":
        # 2.79's t has visifac but not the lamp colour: in radiance units, t * lacol's
        # luminance (2.79's t for a white lamp of energy 1)
        fac = {"energy": t * luminance(lacol), "shader": specfac, "normal": dot(v, n)}[
            p["specular_ramp_input"]]
        spec_col = _ramped(p, "specular", spec_col, fac)
    spec = [t * lacol[k] * spec_col[k] for k in range(3)]
    return diff, spec


def shade_lamp_loop(p, n, lights, v):
    """shade_lamp_loop: the lamps' diffuse and specular summed, the ambient added to the
    diffuse, then ramp_diffuse_result on that and ramp_spec_result on the specular (the
    Result inputs), then their sum. lights: [(l, irradiance)]."""
    diff, spec = [0.0] * 3, [0.0] * 3
    for l, irradiance in lights:
        d, s = shade_one_light_ramps(p, n, l, v, irradiance)
        diff = [diff[k] + d[k] for k in range(3)]
        spec = [spec[k] + s[k] for k in range(3)]
    # 'prevent only shadow lamps from producing negative colors' (shr->shad, shr->spec)
    diff = [max(c, 0.0) for c in diff]
    spec = [max(c, 0.0) for c in spec]
    combined = [diff[k] + p["ambient"] * p["world_ambient"][k] for k in range(3)]
    if p["use_diffuse_ramp"] and p["diffuse_ramp_input"] == "result":
        combined = _ramped(p, "diffuse", combined, luminance(combined))
    if p["use_specular_ramp"] and p["specular_ramp_input"] == "result":
        spec = _ramped(p, "specular", spec, luminance(spec))
    return tuple(combined[k] + spec[k] for k in range(3))
