"""Direct collocation of an :class:`~uturn_ocp.ocp.Ocp`: the method object, the mesh, the
solution polynomial and its error estimate."""
from .collocation import Collocation, coefficients, lagrange
from .direct_collocation import DirectCollocation
from .error import defects, error_estimate, limit_excess, test_points
from .mesh import Polynomial, graded
from .structure import Structure
from .transcription import Transcription

__all__ = ["Collocation", "coefficients", "lagrange", "DirectCollocation", "Structure",
           "Transcription", "defects", "error_estimate", "limit_excess", "test_points",
           "Polynomial", "graded"]
