"""The public Python API, for scripts, batch jobs and render farms (needs bpy).

    import addon.api as sm            # inside Blender: from bl_ext.user_default.shading_models.addon import api
    report = sm.shade(bpy.context.selected_objects, model="blinn_phong", frequency="gouraud")

Parameter names are those of the model files in ``nodegroups/`` (see ``python -m addon models``).
"""


def add_models_dir(folder) -> dict:
    """Add a folder of model files for this Blender session, as the preference's folder is:
    its models then work everywhere the bundled ones do (shade, apply, the panel, the CLI's
    ``models`` and the comparison). Returns {'loaded': [model ids], 'rejected':
    ['file:line: reason', ...]} for that folder; a bad file is rejected, never raised.
    Raises ValueError, changing nothing, when ``folder`` is not a folder."""
    import bpy

    from .blender.ui import library, preferences
    from .core import models

    models.add_user_folder(library.SESSION_SOURCE, folder)
    if hasattr(bpy.types.Scene, "sm_settings"):  # registered: rebuild the generated settings
        preferences.reload_models()
    return models.folder_report(folder)


def shade(objects, model="blinn_phong", frequency="gouraud", *, params=None, scene=None,
          shadows=None, threads=None):
    """Shade mesh objects with a model under the scene's lights and active camera.

    objects   : an object, an object's name, or an iterable of those (non-meshes, unknown
                names and removed objects are reported as skipped; anything else, None
                included, is a TypeError)
    model     : a model id from ``nodegroups/`` (e.g. "lambert", "blinn_phong")
    frequency : "flat" (one color per face) or "gouraud" (one color per vertex)
    params    : {parameter name: value} by the model file's names; the rest are defaults. A
                colour band (Blender Internal's ramps) is a list of 1 to 32 stops
                [position, [r, g, b, a]], e.g. {"use_diffuse_ramp": True, "diffuse_ramp":
                [[0.0, [0, 0, 0, 1]], [0.5, [1, 1, 1, 1]]]}
    scene     : the scene whose lights and camera are used (default: the context's)
    shadows   : None follows the scene (a light casts when its Cast Shadow is on; an object
                blocks light when it is visible to shadow rays and not hidden for render),
                True makes every light cast, False is the classic formula alone (today's
                values exactly). Hard shadows from each light's centre, exact (docs/shadows.md)
    threads   : how many threads shade the points (the same colors bit for bit); None takes
                the Numpy Pass Threads preference, 1 without preferences

    The evaluated mesh (modifiers applied) is shaded in world space and the linear radiance
    stored as FLOAT_COLOR attributes: ``sm_gouraud`` (POINT, or CORNER where the mesh has
    split normals) or ``sm_flat`` (CORNER, constant per face). An object unchanged since its
    last pass is not recomputed. Returns a ``ShadeReport`` (addon.blender.backends.software_pass):
    ``print(report)`` gives a summary, ``report[name]`` one object's entry (status 'done',
    'cached' or 'skipped', reason, seconds, lights, bad: points made black); a bad model,
    frequency or parameter is in ``report.errors`` and nothing changes.
    """
    from .blender.backends import software_pass

    return software_pass.shade(objects, model, frequency, params=params, scene=scene,
                               shadows=shadows, threads=threads)


def apply(objects, model, frequency="phong", params=None, *, scene=None, shadows=None,
          backend="geometry_nodes") -> dict:
    """Give every material slot of ``objects`` a material of ``model`` at ``frequency``.

    frequency : "phong" or "flat_normal" (the node group per pixel, with the smooth or the
                face's true normal), or "flat" / "gouraud" (colours per face / per vertex
                in the ``sm_flat`` / ``sm_gouraud`` attributes)
    backend   : for "flat" and "gouraud": "geometry_nodes" (the default) adds a Geometry
                Nodes modifier, last in each mesh's stack, that computes the colours live
                (lights, camera, mesh, transform) with no Python, also on a farm with
                scripts off (docs/geometry-nodes.md); "software" only shows what ``shade``
                (the numpy pass) stored: run ``shade`` first. Either way the material is
                the same; applying with the other backend or a per-pixel frequency removes
                the modifier, and ``revert`` removes it too.
    params    : starting values override those read from each slot's Principled BSDF
                (the modifier takes the object's first slot's); colour bands as for
                ``shade``; every backend carries them (a band is baked into the look's
                node groups: the first apply of a new band builds them, seconds for
                Blender Internal)

    shadows   : per pixel (phong, flat_normal), None gives each light with Cast Shadow an
                exact shadow in Cycles through an OSL script node (CPU, Shading System: Open
                Shading Language; the report's 'warnings' says so when the scene lacks it),
                True every light, False none (the classic formula alone)

    Lights drive the material without Python (drivers on their transform, power and color),
    so the file renders on a farm with scripts off. The slots' own materials are kept for
    ``revert``. ``objects`` as for ``shade``. Returns {'materials': [...], 'lights': [...],
    'skipped': [(name, why)]}. The whole selection is checked first: a bad model, frequency
    or parameter, a value the model refuses in any slot's material (a NaN Roughness), an
    unknown name or a removed object raises ValueError before anything changes; what is
    not objects raises TypeError.
    """
    from .blender.backends import applying

    return applying.apply(objects, model, frequency, params, scene=scene, shadows=shadows,
                           backend=backend)


def revert(objects) -> dict:
    """Put back exactly the material every slot had before ``apply`` (also after the file
    was saved and reopened), remove our Geometry Nodes modifiers, and remove the generated
    materials and node groups nothing uses. What is ours comes from the record ``apply``
    keeps in the file (docs/limits.md, Ownership): a slot whose material is not the one
    apply put there (a renamed copy of ours, a material of the user's carrying our
    properties) is left as it is. ``objects`` as for ``apply``. Returns {'restored':
    number of slots, 'kept': [(object name, slot index, material name)] left as they are}."""
    from .blender.backends import applying

    return applying.revert(objects)


def fit(objects_or_material, model, *, frequency="phong", params_fixed=None):
    """The parameters of ``model`` that best reproduce a material's Principled BSDF as
    Cycles renders it ("Match my material"; docs/fitting.md).

    objects_or_material : a Material, or objects as for ``shade`` (each distinct material
                          in their slots is fitted; a generated one stands for its original)
    model               : a model id
    frequency           : the frequency the fitted parameters are meant for, validated as
                          for ``apply``; the fit itself is of the model per pixel (the BRDF)
    params_fixed        : {name: value} held fixed (an enum or bool given here is not tried)

    The target: a sphere with the material, rendered by Cycles (1 exact sample, direct
    light only) under one sun per phase angle 0, 30, ..., 150 degrees, cached per
    material setting. The fit: weighted least squares on linear radiance (one weight per
    pixel), a bounded Levenberg-Marquardt from several starts, the starting rule (the
    mapping ``apply`` uses) first, every enum and bool tried; it never ends worse than
    the rule. Returns a ``FitReport``: ``report.params`` (name -> value, ready for
    ``apply(..., params=report.params)``), ``report.error_before`` (the rule) and
    ``report.error_after`` (relative RMSE over the direction set), ``report.matched``
    (within 10 %), ``report.message``; ``report[material name]`` per material. A bad
    model, frequency or parameter raises ValueError before anything is rendered.
    """
    from .blender.batch import fitting

    return fitting.fit(objects_or_material, model, frequency=frequency,
                       params_fixed=params_fixed)
