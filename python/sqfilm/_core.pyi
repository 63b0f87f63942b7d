"""Type stubs of sqfilm._core, the C++ core (pybind11).

Arrays: float64 and int32, C order; shapes in the docstrings ("(n, 3) float64"). Arguments marked
C-contiguous are taken by reference without a copy and must have exactly that dtype.
"""

from typing import Any, ClassVar, Dict, List, Optional, Tuple, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int32]

class CoreError(RuntimeError): ...

# --- geometry ---------------------------------------------------------------------------------

class Cylinder:
    """Tube wall x^2 + y^2 = radius^2, 0 <= z <= height."""

    def __init__(self, radius: float, height: float) -> None: ...
    @property
    def radius(self) -> float: ...
    @property
    def height(self) -> float: ...
    def project(self, X: FloatArray, /) -> FloatArray:
        """X: (n, 3) float64 C-contiguous -> (n, 3) closest points on the wall."""

class SuperQuadric:
    """Super-ellipsoid ((|p1/a|^lam_h + |p2/b|^lam_h)^(lam_v/lam_h) + |p3/c|^lam_v)^(1/lam_v) = 1,
    p = R^T (x - c); SuperQuadric(lam, r_s, centre, R) is the paper's ||p||_lam = r_s."""

    @overload
    def __init__(self, lam: int, r_s: float, centre: ArrayLike, R: ArrayLike) -> None:
        """The paper's object (a = b = c = r_s, lam_h = lam_v = lam even); centre: (3,), R: (3, 3)."""
    @overload
    def __init__(self, axes: ArrayLike, lam_h: float, lam_v: float, centre: ArrayLike, R: ArrayLike) -> None:
        """Semi-axes (a, b, c) > 0, exponents lam_h, lam_v >= 2; centre: (3,), R: (3, 3)."""
    @property
    def lam(self) -> int:
        """The paper's exponent, 0 outside the paper's family."""
    @property
    def r_s(self) -> float:
        """The level set's length scale s (r_s for the paper's family)."""
    @property
    def scale(self) -> float:
        """s: r_s for the paper's family, (a b c)^(1/3) otherwise; phi = s (F - 1)."""
    @property
    def axes(self) -> FloatArray:
        """(3,) semi-axes (a, b, c)."""
    @property
    def lam_h(self) -> float: ...
    @property
    def lam_v(self) -> float: ...
    @property
    def paper_family(self) -> bool:
        """a = b = c and lam_h = lam_v even (the paper's exact formulas)."""
    @property
    def centre(self) -> FloatArray:
        """(3,)"""
    @property
    def R(self) -> FloatArray:
        """(3, 3)"""
    def level(self, X: FloatArray, /) -> FloatArray:
        """X: (n, 3) -> (n,) phi = s (F(p) - 1) (= ||p||_lam - r_s for the paper's family)."""
    def gradient(self, X: FloatArray, /) -> FloatArray:
        """X: (n, 3) -> (n, 3) grad phi."""
    def normal(self, X: FloatArray, /) -> FloatArray:
        """X: (n, 3) -> (n, 3) unit outward normals."""
    def project(self, X: FloatArray, /) -> FloatArray:
        """X: (n, 3) -> (n, 3) points on the surface (Newton along the normal)."""
    def project_radial(self, X: FloatArray, /) -> FloatArray:
        """X: (n, 3) -> (n, 3) points on the surface along the ray from the centre."""
    def hessian(self, x: ArrayLike, /) -> FloatArray:
        """x: (3,) -> (3, 3) Hessian of phi."""
    def normal_curvature(self, x: ArrayLike, d: ArrayLike) -> float:
        """Normal curvature at x on the surface along the unit tangent d."""
    def cone_density(self, y: ArrayLike) -> float:
        """N(R^T y)^-3 = F^-3 / s^3 for an offset y from the centre."""
    def cone_density_gradient(self, y: ArrayLike) -> FloatArray:
        """(3,) gradient of cone_density."""
    def volume(self) -> float: ...
    def z_min(self) -> float: ...
    def z_max(self) -> float: ...
    def max_radius(self) -> float: ...
    def support(self, v: ArrayLike, /) -> float:
        """max over the object of v . (x - c), v: (3,)."""

def superquadric_volume(lam: int, r_s: float) -> float: ...
def superellipsoid_volume(axes: ArrayLike, lam_h: float, lam_v: float) -> float: ...
def rotation_zyx(phi: float, theta: float, psi: float) -> FloatArray:
    """R = R_z(psi) R_y(theta) R_x(phi), (3, 3)."""

def film_area(X: FloatArray, F: IntArray) -> float:
    """X: (n, 3) float64, F: (m, 3) int32, both C-contiguous -> area."""

def film_area_gradient(X: FloatArray, F: IntArray) -> FloatArray:
    """-> (n, 3)"""

def film_column_volume(X: FloatArray, F: IntArray) -> float: ...
def film_column_volume_gradient(X: FloatArray, F: IntArray) -> FloatArray:
    """-> (n, 3)"""

def triangle_area_hessian(x1: ArrayLike, x2: ArrayLike, x3: ArrayLike, /) -> FloatArray:
    """(9, 9), vertex-major xyz blocks."""

def triangle_column_volume_hessian(x1: ArrayLike, x2: ArrayLike, x3: ArrayLike, /) -> FloatArray:
    """(9, 9), vertex-major xyz blocks."""

def triangle_area_hessian_along(
    x1: ArrayLike, x2: ArrayLike, x3: ArrayLike, d1: ArrayLike, d2: ArrayLike, d3: ArrayLike, /
) -> FloatArray:
    """(3, 3): d2 A / dt_i dt_j for x_i + t_i d_i."""

def triangle_column_volume_hessian_along(
    x1: ArrayLike, x2: ArrayLike, x3: ArrayLike, d1: ArrayLike, d2: ArrayLike, d3: ArrayLike, /
) -> FloatArray:
    """(3, 3): d2 V / dt_i dt_j for x_i + t_i d_i."""

def wall_gap(X: FloatArray, E: ArrayLike, r: float) -> Tuple[float, float, FloatArray, FloatArray]:
    """E: (k, 2) wall edges -> (area, volume, grad_area (n, 3), grad_volume (n, 3))."""

class ConeQuadrature:
    """Quadrature of the cone volume."""

    edge_points: int
    panel_points: int
    first_panel: float
    growth: float
    chord_points: int
    arc_points: int
    strip_spacing: float
    def __init__(self) -> None: ...
    @staticmethod
    def reference_fan() -> ConeQuadrature:
        """The rule of the fan a Film adds its cone-volume strips to."""

def loop_integrals(
    object: SuperQuadric, loop: FloatArray, gradients: bool = False, quadrature: ConeQuadrature = ...
) -> Dict[str, Any]:
    """loop: (m, 3) points on the object, counter-clockwise seen from the upper side. Keys: length,
    cap_column_volume, cone_volume_lower, sliver_area (float), vector_area_lower, moment_lower,
    network_force, network_torque ((3,)), and with gradients grad_cap_column_volume,
    grad_cone_volume_lower, grad_sliver_area ((m, 3))."""

def cone_volume_change(object: SuperQuadric, ref: FloatArray, loop: FloatArray, quadrature: ConeQuadrature = ...) -> float:
    """cone_volume_lower(loop) - cone_volume_lower(ref), from the strip between the two (m, 3) loops."""

def wetted_area(object: SuperQuadric, loop: FloatArray, quadrature: ConeQuadrature = ..., surface_area: float = -1.0) -> float:
    """|S_lower| of the (m, 3) loop by the pole fan (surface_area < 0: the object's, computed when needed)."""

def wetted_area_change(object: SuperQuadric, ref: FloatArray, loop: FloatArray, quadrature: ConeQuadrature = ...) -> float:
    """wetted_area(loop) - wetted_area(ref), from the strip between the two (m, 3) loops."""

def wetted_area_gradient(object: SuperQuadric, loop: FloatArray, quadrature: ConeQuadrature = ...) -> FloatArray:
    """d|S_lower|/d loop points, (m, 3)."""

def object_surface_area(object: SuperQuadric, quadrature: ConeQuadrature = ...) -> float:
    """The object's whole surface area."""

def wetted_area_density(object: SuperQuadric, offsets: FloatArray) -> FloatArray:
    """g(y) = |grad F| F^-3 at (n, 3) offsets from the centre -> (n,)."""

def surface_conormal(object: SuperQuadric, loop: FloatArray, quadrature: ConeQuadrature = ...) -> Tuple[FloatArray, FloatArray]:
    """(int mu ds, int (x - c) x mu ds) along the contact curve, mu the conormal of S_lower pointing out of it."""

# --- film, upkeep, solver ---------------------------------------------------------------------

class Sizing:
    """Target edge length: edge_near at the object, + growth * distance, <= edge_far."""

    edge_near: float
    edge_far: float
    growth: float
    curvature_angle: float
    edge_min: float
    def __init__(
        self, edge_near: float, edge_far: float, growth: float = 0.3, curvature_angle: float = 0.0, edge_min: float = 0.0
    ) -> None: ...

class UpkeepOptions:
    split: bool
    collapse: bool
    flip: bool
    smooth_passes: int
    smooth_relax: float
    split_ratio: float
    collapse_ratio: float
    needle_angle_deg: float
    needle_chord_ratio: float
    def __init__(self) -> None: ...

class UpkeepReport:
    @property
    def splits(self) -> int: ...
    @property
    def collapses(self) -> int: ...
    @property
    def flips(self) -> int: ...

class Method:
    __members__: ClassVar[Dict[str, Method]]
    newton: ClassVar[Method]
    gradient: ClassVar[Method]
    def __init__(self, value: int) -> None: ...
    def __int__(self) -> int: ...
    def __index__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...
    def __ne__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def value(self) -> int: ...

class SolveStatus:
    __members__: ClassVar[Dict[str, SolveStatus]]
    converged: ClassVar[SolveStatus]
    max_iterations: ClassVar[SolveStatus]
    loop_collapsed: ClassVar[SolveStatus]
    stalled: ClassVar[SolveStatus]
    branch_ended: ClassVar[SolveStatus]
    def __init__(self, value: int) -> None: ...
    def __int__(self) -> int: ...
    def __index__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...
    def __ne__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def value(self) -> int: ...

class Strategy:
    """Which rung of equilibrate_at's ladder produced a result."""

    __members__: ClassVar[Dict[str, Strategy]]
    direct: ClassVar[Strategy]
    warm: ClassVar[Strategy]
    substeps: ClassVar[Strategy]
    descent_flow: ClassVar[Strategy]
    fixed_mesh: ClassVar[Strategy]
    def __init__(self, value: int) -> None: ...
    def __int__(self) -> int: ...
    def __index__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...
    def __ne__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def value(self) -> int: ...

class RegularisationOptions:
    """Inertia correction of the KKT matrix (IPOPT's rule; shifts in units of the mean diagonal of
    the mass-scaled Hessian)."""

    first: float
    minimum: float
    maximum: float
    increase_first: float
    increase: float
    decrease: float
    floor: float
    tiny_pivot: float
    def __init__(self) -> None: ...

class LineSearchOptions:
    """Backtracking on the merit function, and the face guard."""

    armijo: float
    backtrack: float
    max_backtracks: int
    roundoff: float
    face_turn_cos: float
    face_quality: float
    quality_loss: float
    def __init__(self) -> None: ...

class UpkeepPolicy:
    """When the mesh asks for upkeep between sweeps."""

    min_angle_deg: float
    after_convergence: bool
    on_prediction: bool
    hard_min_angle_deg: float
    even_loops: bool
    curvature_slack: float
    def __init__(self) -> None: ...

class PredictorOptions:
    """First-order continuation of the equilibrium in the pose."""

    enabled: bool
    fd_displacement: float
    max_shift: float
    reuse_factorisation: bool
    corrector_reuses: bool
    second_order: bool
    min_alignment: float
    def __init__(self) -> None: ...

class ContinuationOptions:
    """Continuation in the pose with step control."""

    first_step: float
    max_step: float
    min_step: float
    grow: float
    easy_iterations: int
    hard_iterations: int
    slow_down: float
    shrink: float
    max_step_iterations: int
    start_slope: float
    start_smoothing: int
    coarse_edge: float
    wall_clearance: float
    finish_attempts: int
    def __init__(self) -> None: ...

class FallbackOptions:
    """The ladder equilibrate_at climbs when a warm solve fails."""

    substeps: bool
    fixed_mesh: bool
    descent_flow: bool
    flow_max_iterations: int
    def __init__(self) -> None: ...

class SolverOptions:
    method: Method
    tol_area_rel: float
    tol_grad: float
    tol_volume_rel: float
    max_iterations: int
    max_sweeps: int
    sweep_iterations: int
    stall_retries: int
    reuse_steps: int
    reuse_contraction: float
    jiggle: float
    seed: int
    upkeep: bool
    upkeep_options: UpkeepOptions
    upkeep_policy: UpkeepPolicy
    regularisation: RegularisationOptions
    line_search: LineSearchOptions
    predictor: PredictorOptions
    fallback: FallbackOptions
    continuation: ContinuationOptions
    collapse_length_factor: float
    neck_pinch: bool
    def __init__(self) -> None: ...

class SolveTimings:
    """Where a solve spent its time (seconds of the solving thread's CPU time)."""

    @property
    def evaluate(self) -> float: ...
    @property
    def assemble(self) -> float: ...
    @property
    def factorise(self) -> float: ...
    @property
    def upkeep(self) -> float: ...
    @property
    def predictor(self) -> float: ...

class SolveReport:
    @property
    def status(self) -> SolveStatus: ...
    @property
    def strategy(self) -> Strategy: ...
    @property
    def reason(self) -> str: ...
    @property
    def iterations(self) -> int: ...
    @property
    def predictor_steps(self) -> int: ...
    @property
    def gradient_evaluations(self) -> int: ...
    @property
    def factorisations(self) -> int: ...
    @property
    def sweeps(self) -> int: ...
    @property
    def upkeeps(self) -> int: ...
    @property
    def continuation_steps(self) -> int: ...
    @property
    def area(self) -> float: ...
    @property
    def volume(self) -> float: ...
    @property
    def dp(self) -> float: ...
    @property
    def residual(self) -> float: ...
    @property
    def seconds(self) -> float: ...
    @property
    def timings(self) -> SolveTimings: ...
    @property
    def converged(self) -> bool: ...

class MeshQuality:
    @property
    def min_angle_deg(self) -> float: ...
    @property
    def max_angle_deg(self) -> float: ...
    @property
    def min_edge_ratio(self) -> float: ...
    @property
    def max_edge_ratio(self) -> float: ...

class Forces:
    """Film force and torque on the object, 2 gamma = 1. Each vector attribute is a new (3,) array."""

    def __init__(self) -> None: ...
    @property
    def Fn(self) -> FloatArray:
        """(3,) network force: tension along the contact line."""
    @property
    def Fp(self) -> FloatArray:
        """(3,) pressure force."""
    @property
    def taun(self) -> FloatArray:
        """(3,) network torque about the object's centre."""
    @property
    def taup(self) -> FloatArray:
        """(3,) pressure torque about the object's centre."""
    @property
    def contact_length(self) -> float: ...
    def __getstate__(self) -> Tuple[FloatArray, FloatArray, FloatArray, FloatArray, float]: ...
    def __setstate__(self, state: Tuple[Any, ...], /) -> None: ...

class Film:
    """A film mesh in the tube with its constraint surfaces and volume target."""

    object_below: bool
    sizing: Sizing
    dp: float
    @staticmethod
    def make_free(wall: Cylinder, object: SuperQuadric, z_plane: float, target_volume: float, sizing: Sizing) -> Film: ...
    @staticmethod
    def make_attached(wall: Cylinder, object: SuperQuadric, z_plane: float, target_volume: float, sizing: Sizing) -> Film: ...
    @staticmethod
    def from_arrays(
        wall: Cylinder,
        object: SuperQuadric,
        vertices: ArrayLike,
        faces: ArrayLike,
        tags: ArrayLike,
        target_volume: float,
        sizing: Sizing,
        object_below: bool,
        dp: float,
        cone_reference: Optional[Tuple[ArrayLike, float, int]] = None,
        path_term: Optional[Tuple[ArrayLike, float, ArrayLike, ArrayLike]] = None,
        linearisation: Optional[Tuple[ArrayLike, float, float]] = None,
    ) -> Film:
        """vertices (n, 3), faces (m, 3), tags (n,) as saved from a film; cone_reference,
        path_term and linearisation as Film.cone_reference, Film.path_term and
        Film.linearisation give them."""
    @property
    def vertices(self) -> FloatArray:
        """(n, 3) float64 (copy)."""
    @property
    def faces(self) -> IntArray:
        """(m, 3) int32 (copy)."""
    @property
    def tags(self) -> IntArray:
        """(n,) 0 interior, 1 wall, 2 object."""
    @property
    def object_loop(self) -> List[int]: ...
    @property
    def wall_loop(self) -> List[int]: ...
    @property
    def attached(self) -> bool: ...
    @property
    def n_vertices(self) -> int: ...
    @property
    def n_faces(self) -> int: ...
    @property
    def target_volume(self) -> float: ...
    @property
    def object(self) -> SuperQuadric: ...
    @property
    def wall(self) -> Cylinder: ...
    def area(self) -> float:
        """The energy: film triangles + wall gaps - cos(contact_angle) * wetted_area."""
    contact_angle: float
    """Contact angle on the object through the lower bubble, rad in (0, pi)."""
    def wetted_area(self) -> float:
        """|S_lower|: the object's surface below the contact loop (0 when free)."""
    @property
    def cone_reference(self) -> Optional[Tuple[FloatArray, float, int]]:
        """(loop (m, 3) in the object's body frame, its cone volume, strips chained onto its fan) of
        the cone-volume reference, or None."""
    @property
    def path_term(self) -> Optional[Tuple[FloatArray, float, FloatArray, FloatArray]]:
        """(correction (n, 3), dmu, dcentre (3,), drotation (3,)): what the corrector added to the
        last warm pose's first-order prediction and that pose's move, the next prediction's
        second-order term; or None."""
    @property
    def linearisation(self) -> Optional[Tuple[FloatArray, float, float]]:
        """(points (n, 3), mu, shift): where the solver's last factorisation of the film's Hessian
        was made (the vertices, the multiplier, the inertia correction's shift), the next warm
        prediction's Hessian; or None."""
    def reset_cone_reference(self) -> None: ...
    def volume_lower(self) -> float: ...
    def evaluate(self) -> Tuple[float, float, FloatArray, FloatArray]:
        """-> (area, volume, grad_area (n, 3), grad_volume (n, 3))."""
    def set_vertices(self, vertices: FloatArray) -> None:
        """vertices: (n, 3) float64, the same connectivity."""
    def forces(self) -> Forces: ...
    def set_object_pose(self, centre: ArrayLike, R: ArrayLike) -> None: ...
    def project_boundary(self) -> None: ...
    def equilibrate(self, options: SolverOptions) -> SolveReport: ...
    def equilibrate_at(self, centre: ArrayLike, R: ArrayLike, options: SolverOptions) -> SolveReport:
        """Move the object to (centre, R) and equilibrate there, warm (predictor, then the fallback ladder)."""
    @staticmethod
    def attached_by_continuation(
        wall: Cylinder, object: SuperQuadric, target_volume: float, sizing: Sizing, options: SolverOptions,
        rest_height: float = ...,
        contact_angle: float = ...,
    ) -> Tuple[Film, SolveReport]:
        """The attached equilibrium at the object's pose from scratch, reached from the flat film at
        rest_height (default h/2) -> (film, report); report.converged is False when the attached
        branch ended before the pose (no attached state there)."""
    def upkeep(self, options: UpkeepOptions) -> UpkeepReport: ...
    def validate(self, tol: float = 1e-12) -> None: ...
    def quality(self) -> MeshQuality: ...
    def self_intersects(self) -> bool: ...
    def copy(self) -> Film: ...
    def closed(self) -> Film:
        """Detachment: the film with its contact hole closed."""

def curvature_sizes(film: Film) -> List[float]: ...
def curvature_sizes_of(vertices: ArrayLike, faces: ArrayLike, angle: float, min_edge: float) -> List[float]: ...
class Correction:
    """Amounts to add to area, dp, total force and torque of an equilibrated film (2 gamma = 1)."""

    @property
    def area(self) -> float:
        """-excess"""
    @property
    def dp(self) -> float: ...
    @property
    def force(self) -> FloatArray:
        """(3,)"""
    @property
    def torque(self) -> FloatArray:
        """(3,) about the object's centre."""
    @property
    def excess(self) -> float:
        """Estimated excess of the discrete Lagrangian over the smooth film's."""

def consistency_correction(film: Film, step: float = 1e-5, volume_step: float = 1e-5,
                           response_steps: int = 1) -> Correction:
    """The a-posteriori correction of an equilibrated film for its leading discretisation error
    (zero for a free film); RuntimeError if the reduced Hessian cannot be factorised."""

def corrected_forces(film: Film, correction: Correction) -> Forces:
    """The film's forces with a correction applied (Fp on the corrected dp, Fn the rest)."""

def face_opposite_vertices(faces: IntArray, n_vertices: int) -> IntArray:
    """faces (m, 3) -> (m, 3): the vertex across the edge facing each corner, -1 on the boundary."""

def interpolation_excess(vertices: FloatArray, faces: IntArray, opposite: IntArray) -> Tuple[float, FloatArray]:
    """-> (total, per_face (m,))"""

class Neck:
    """The shortest level curve of the edge distance from a contact loop below the other boundary."""

    @property
    def length(self) -> float:
        """Its length (inf if there is none)."""
    @property
    def level(self) -> float:
        """Its distance from the loop along the mesh's edges."""

def narrowest_neck(vertices: FloatArray, faces: IntArray, loop: List[int], others: List[int]) -> Neck:
    """The shortest level curve of the edge distance from ``loop`` below the nearest vertex of
    ``others`` (every level if empty); RuntimeError for an index out of range."""

def film_neck(film: Film) -> Neck:
    """The film's narrowest neck between its contact loop and its other boundary (none if free)."""

def newton_directions(film: Film) -> FloatArray:
    """(n, 3)"""

def symmetric_start_rotation(lam: int, R: ArrayLike) -> FloatArray:
    """The rotation with R's surface whose body axes are the world's, nearest to R."""

def newton_hessian(film: Film, mu: float) -> FloatArray:
    """(n, n) dense reduced Hessian of A - mu V along newton_directions (small films only)."""

def plane_section(object: SuperQuadric, z_plane: float, spacing: float) -> FloatArray:
    """(m, 3)"""
