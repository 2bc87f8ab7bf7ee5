"""Reading Blender: meshes, cameras, lights, shadow casters and colour management turned into
the core's numpy arrays (in bulk); the depsgraph's geometry counters (``handlers``), settings
changed for a while and put back (``saved``), what differs between the supported Blenders
(``versions``) and every node socket by identifier or name (``sockets``)."""
