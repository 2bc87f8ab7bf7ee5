"""Long jobs on a scene, for the command line, the API and the farm: exact Cycles stills,
comparison sheets, fitting a model to a material, render jobs, opening and saving files."""
