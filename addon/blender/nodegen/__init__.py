"""Compiling GL state into nodes: a state key decides what is emitted (key.py), one group per key
is built from small emitters (equation.py, builder.py) and cached (compiler.py); per vertex a
Geometry Nodes group lights the mesh (per_vertex.py), per pixel a shader group does
(compiler.py); numbers reach sockets through drivers (drivers.py); the user's own nodes are
kept aside and given back (user_nodes.py)."""
