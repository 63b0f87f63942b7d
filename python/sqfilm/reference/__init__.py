"""Pure-numpy reference twin of the sqfilm core (slow, clear, tested against the C++ core).

Modules:

- :mod:`.film` -- film area / column volume, gradients, per-triangle FD Hessians, wall gap,
  boundary edges, a disk mesh;
- :mod:`.superquadric` -- rotations, level function and normal, volume (closed form and
  cube-map quadrature), cube-sphere triangulation of the object;
- :mod:`.loop` -- S_lower integrals by clipped facet sums (and exact ones for a sphere), cap
  column volume, network force and torque, the cone-volume change between two loops;
- :mod:`.minimize` -- a projected-gradient minimiser of a free film.
"""
from .film import (FD_STEP, boundary_edges, curvature_sizes, disk_mesh, perturbed_disk_mesh, film_area, film_area_gradient,
                   film_column_volume, film_column_volume_gradient, triangle_area_gradient,
                   triangle_area_hessian, triangle_column_volume_gradient,
                   triangle_column_volume_hessian, wall_gap)
from .loop import (cap_column_volume, cone_volume_change, horizontal_loop, loop_integrals_facets, network_force,
                   sphere_loop_integrals_exact)
from .minimize import film_energy_volume, minimize_projected_gradient
from .superquadric import (cube_sphere, lam_norm, level, level_gradient, outward_normal,
                           rotation_x, rotation_y, rotation_z, rotation_zyx, superquadric_volume,
                           radial_point, superquadric_volume_numeric, triangulate_superquadric)

__all__ = [
    "FD_STEP", "boundary_edges", "curvature_sizes", "disk_mesh", "perturbed_disk_mesh", "film_area", "film_area_gradient",
    "film_column_volume", "film_column_volume_gradient", "triangle_area_gradient",
    "triangle_area_hessian", "triangle_column_volume_gradient", "triangle_column_volume_hessian",
    "wall_gap", "cap_column_volume", "cone_volume_change", "horizontal_loop", "loop_integrals_facets", "network_force",
    "sphere_loop_integrals_exact", "film_energy_volume", "minimize_projected_gradient",
    "cube_sphere", "lam_norm", "level", "level_gradient", "outward_normal", "rotation_x",
    "radial_point", "rotation_y", "rotation_z", "rotation_zyx", "superquadric_volume",
    "superquadric_volume_numeric", "triangulate_superquadric",
]
