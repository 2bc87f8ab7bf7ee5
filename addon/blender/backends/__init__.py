"""The backends that put a model into Blender: the numpy software pass into colour
attributes, shader node groups and materials, the Geometry Nodes modifier, per-pixel shadow
rays, and applying a look (apply, live refresh, revert)."""
