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
