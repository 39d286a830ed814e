"""The vocabulary of the figures, light enough for the CLI's argument parser (no NumPy).

- ``BOTTOM`` — bottom-layer quantities a map can show: name -> (description, unit, signed);
- ``PARTICLE`` — per-particle quantities of the snapshots, same layout;
- ``CLASSES`` — particle class codes (VTK ``class`` array, 3-D colouring);
- ``VIEWS`` — animation views and their default field; ``ANIMATION_FORMATS``.
"""
from __future__ import annotations

#: Particle classes (VTK ``class`` array, 3-D colouring): code -> name.  The bottom layer
#: (iz = 0) wins over the trailing face (ix = 0, pushed by the piston), which wins over
#: the other outer faces (surface).
CLASSES = {0: "bottom layer", 1: "trailing face", 2: "surface", 3: "interior"}

#: Bottom-layer quantities a map can show: name -> (description, unit, signed).
BOTTOM = {
    "speed": ("speed |v|", "m/s", False),
    "slip_velocity": ("slip velocity v_x", "m/s", True),
    "dissipation": ("dissipation per frame", "J", False),
    "shear_force": ("shear force F_x", "N", True),
    "normal_force": ("normal force F_z", "N", False),
    "contacts": ("junctions", "1", False),
    "height": ("height z", "m", False),
}

#: Per-particle quantities of the snapshots: name -> (description, unit, signed).
PARTICLE = {
    "speed": ("speed |v|", "m/s", False),
    "vx": ("velocity v_x", "m/s", True),
    "vz": ("velocity v_z", "m/s", True),
    "force": ("force |F|", "N", False),
    "fx": ("force F_x", "N", True),
    "fz": ("force F_z", "N", True),
    "contacts": ("junctions", "1", False),
    "displacement": ("displacement |u| since the first frame", "m", False),
    "height": ("height z", "m", False),
    "class": ("particle class", "1", False),
}

#: Animation views -> default field.
VIEWS = {"bottom": "speed", "3d": "speed", "spacetime": "slip_velocity"}
ANIMATION_FORMATS = ("auto", "mp4", "gif")
