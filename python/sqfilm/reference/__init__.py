"""Pure-numpy reference twin of the sqfilm core (slow, clear, tested against the C++ core).

Modules:

- :mod:`.film` -- film area / column volume, gradients, per-triangle FD Hessians, wall gap,
  boundary edges, a disk mesh;
- :mod:`.superquadric` -- rotations, level function and normal, volume (closed form and
  cube-map quadrature), cube-sphere triangulation of the object;
- :mod:`.loop` -- S_lower integrals by clipped facet sums (and exact ones for a sphere), cap
  column volume, network force and torque, the cone-volume change between two loops;
- :mod:`.wetted_area` -- the wetted area ``|S_lower|`` by the pole fan, its gradient and the surface
  conormal along the contact curve (the contact angle's terms);
- :mod:`.minimize` -- a projected-gradient minimiser of a free film;
- :mod:`.neck` -- the narrowest neck around a contact loop (the shortest level curve of the edge
  distance from it);
- :mod:`.axisymmetric` -- the exact film around an object of revolution on the tube's axis (a
  shooting solution of the meridian ODE): the truth the convergence studies measure against.
"""
from .film import (FD_STEP, boundary_edges, curvature_sizes, disk_mesh, perturbed_disk_mesh, film_area, film_area_gradient,
                   film_column_volume, film_column_volume_gradient, triangle_area_gradient,
                   triangle_area_hessian, triangle_column_volume_gradient,
                   triangle_column_volume_hessian, wall_gap)
from .loop import (arc_length, cap_column_volume, cone_volume_change, horizontal_loop, loop_integrals_facets,
                   network_force, network_force_midpoint, sphere_loop_integrals_exact)
from .minimize import film_energy_volume, minimize_projected_gradient
from .neck import edge_distance, level_curve_length, narrowest_neck
from .superquadric import (cube_sphere, lam_norm, level, level_gradient, outward_normal, project,
                           rotation_x, rotation_y, rotation_z, rotation_zyx, superquadric_volume,
                           radial_point, superquadric_volume_numeric, triangulate_superquadric)

__all__ = [
    "FD_STEP", "boundary_edges", "curvature_sizes", "disk_mesh", "perturbed_disk_mesh", "film_area", "film_area_gradient",
    "film_column_volume", "film_column_volume_gradient", "triangle_area_gradient",
    "triangle_area_hessian", "triangle_column_volume_gradient", "triangle_column_volume_hessian",
    "wall_gap", "arc_length", "cap_column_volume", "cone_volume_change", "horizontal_loop", "loop_integrals_facets", "network_force",
    "network_force_midpoint",
    "sphere_loop_integrals_exact", "film_energy_volume", "minimize_projected_gradient",
    "edge_distance", "level_curve_length", "narrowest_neck",
    "cube_sphere", "lam_norm", "level", "level_gradient", "outward_normal", "project", "rotation_x",
    "radial_point", "rotation_y", "rotation_z", "rotation_zyx", "superquadric_volume",
    "superquadric_volume_numeric", "triangulate_superquadric",
]
